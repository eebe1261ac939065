#include "nightsky/pipeline/samples_csv.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <memory>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/rotation.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"

namespace nightsky {

Expected<std::uint64_t, std::string> write_samples_csv(const std::vector<std::string>& captures,
                                                       const PipelineConfig& cfg, const Mat3& R,
                                                       const std::string& out_path) {
  // A temporary file renamed over the target at the end (core/safe_output.hpp): a failed or
  // interrupted export leaves the previous CSV as it was.
  auto out = AtomicOutput::open(out_path);
  if (!out) return Unexpected{out.error().message};
  std::unique_ptr<FILE, int (*)(FILE*)> f(::fdopen(::dup(out->fd()), "w"), &std::fclose);
  if (!f) return Unexpected{last_os_error("cannot write ", out_path).message};
  std::fprintf(f.get(),
               "t_ns,utc,status,q0,q1,q2,q3,e_x_arcsec,e_y_arcsec,e_z_arcsec,ra_x_deg,dec_x_deg,"
               "ra_y_deg,dec_y_deg,ra_z_deg,dec_z_deg,judged_e_x_arcsec,judged_e_y_arcsec,"
               "judged_e_z_arcsec\n");
  std::uint64_t rows = 0;
  // The same pipeline again: its decisions (status, judged error) are the estimator's, made once
  // per sample on arrival; only the error about the final R needs R, hence the second pass.
  Pipeline pass(cfg, Pipeline::Source::replay);
  pass.set_sample_hook([&](const SampleEvent& ev) {
    const std::string utc = format_utc_iso(ev.t);
    const std::string status = ev.rejected ? std::string(to_string(*ev.rejected)) : "accepted";
    ++rows;
    if (!ev.obs) {
      std::fprintf(f.get(), "%lld,%s,%s,,,,,,,,,,,,,,,,\n", static_cast<long long>(ev.t.ns),
                   utc.c_str(), status.c_str());
      return;
    }
    const Vec3 e = -so3_log(ev.obs->C_body_itrs * R.transpose());
    const Quat q = quat_from_dcm(*ev.C_body_gcrs);
    std::fprintf(f.get(), "%lld,%s,%s,%.15g,%.15g,%.15g,%.15g,%.6f,%.6f,%.6f",
                 static_cast<long long>(ev.t.ns), utc.c_str(), status.c_str(), q.q0, q.q1, q.q2,
                 q.q3, rad_to_arcsec(e.x()), rad_to_arcsec(e.y()), rad_to_arcsec(e.z()));
    for (int k = 0; k < 3; ++k) {
      const RaDec rd = axis_ra_dec(ev.obs->C_body_cirs, k);
      std::fprintf(f.get(), ",%.9f,%.9f", rd.ra_rad / kRadPerDeg, rd.dec_rad / kRadPerDeg);
    }
    const Vec3& j = *ev.error_rad;
    std::fprintf(f.get(), ",%.6f,%.6f,%.6f\n", rad_to_arcsec(j.x()), rad_to_arcsec(j.y()),
                 rad_to_arcsec(j.z()));
  });
  CaptureReaderOptions reader;
  reader.decompress_thread = true;  // one night: decompressed on a second core
  auto r = replay_captures(captures, pass, {}, reader);
  if (!r) return Unexpected{r.error().to_string()};
  pass.finish();
  if (std::fclose(f.release()) != 0)
    return Unexpected{last_os_error("cannot write ", out_path).message};
  if (auto c = out->commit(); !c) return Unexpected{c.error().message};
  return rows;
}

}  // namespace nightsky
