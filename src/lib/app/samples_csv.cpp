#include "nightsky/app/samples_csv.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "nightsky/app/pipeline.hpp"
#include "nightsky/app/replay.hpp"
#include "nightsky/core/rotation.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/estimator/observation.hpp"

namespace nightsky {

Expected<std::uint64_t, std::string> write_samples_csv(const std::vector<std::string>& captures,
                                                       const Config& cfg, const Mat3& R,
                                                       const std::string& out_path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(out_path.c_str(), "w"), &std::fclose);
  if (!f) return Unexpected{out_path + ": " + std::strerror(errno)};
  std::fprintf(f.get(),
               "t_ns,utc,status,q0,q1,q2,q3,e_x_arcsec,e_y_arcsec,e_z_arcsec,ra_x_deg,dec_x_deg,"
               "ra_y_deg,dec_y_deg,ra_z_deg,dec_z_deg\n");
  ObservationBuilder builder(cfg.earth, cfg.estimator.aberration);
  const double gate = arcsec_to_rad(cfg.estimator.outlier_gate_arcsec);
  std::uint64_t rows = 0;
  Pipeline pass(cfg, Pipeline::Source::replay);
  pass.set_sample_hook([&](const SampleEvent& ev) {
    const std::string utc = format_utc_iso(ev.t);
    if (ev.rejected) {
      std::fprintf(f.get(), "%lld,%s,%s,,,,,,,,,,,,,\n", static_cast<long long>(ev.t.ns),
                   utc.c_str(), std::string(to_string(*ev.rejected)).c_str());
      ++rows;
      return;
    }
    const Observation o = builder.build(ev.t, *ev.C_body_gcrs);
    const Vec3 e = -so3_log(o.C_body_itrs * R.transpose());
    const Quat q = quat_from_dcm(*ev.C_body_gcrs);
    std::fprintf(f.get(), "%lld,%s,%s,%.15g,%.15g,%.15g,%.15g,%.6f,%.6f,%.6f",
                 static_cast<long long>(ev.t.ns), utc.c_str(),
                 e.norm() > gate ? "outlier" : "accepted", q.q0, q.q1, q.q2, q.q3,
                 rad_to_arcsec(e.x()), rad_to_arcsec(e.y()), rad_to_arcsec(e.z()));
    for (int k = 0; k < 3; ++k) {
      const RaDec rd = axis_ra_dec(o.C_body_cirs, k);
      std::fprintf(f.get(), ",%.9f,%.9f", rd.ra_rad / kRadPerDeg, rd.dec_rad / kRadPerDeg);
    }
    std::fputc('\n', f.get());
    ++rows;
  });
  auto r = replay_captures(captures, pass);
  if (!r) return Unexpected{r.error().to_string()};
  if (std::fflush(f.get()) != 0) return Unexpected{out_path + ": " + std::strerror(errno)};
  return rows;
}

}  // namespace nightsky
