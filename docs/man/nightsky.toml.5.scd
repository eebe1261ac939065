nightsky.toml(5) "nightsky" "File Formats"

# NAME

nightsky.toml - configuration of the nightsky programs

# SYNOPSIS

_/etc/nightsky/nightsky.toml_

# DESCRIPTION

A TOML file read by *nightskyd*(8), *nightsky-replay*(1) and *nightsky-report*(1) with
*--config* _FILE_. The unit *nightsky@.service* passes _/etc/nightsky/nightsky.toml_, a conffile
of the Debian package: it lists every key set to its built-in default, so it changes nothing
until edited. An example with the same text is in _/usr/share/nightsky/examples/nightsky.toml_.

Precedence: built-in defaults < this file < command-line flags. Unknown sections or keys, wrong
types and out-of-range values are errors, all reported at once with their key names, before
anything starts; the program then exits 78 (EX_CONFIG). A file that does not exist gives 66
(EX_NOINPUT).

Integers may be written in decimal or as TOML hex, octal or binary literals (0x2F, 0o57,
0b101111). A float key also accepts an integer.

# [earth]

*dut1_s* = 0.0
	UT1 - UTC, seconds (IERS Bulletin A). |dut1_s| < 0.9. Relative accuracy does not depend on
	it.

*xp_arcsec* = 0.0, *yp_arcsec* = 0.0
	Polar motion x and y, arcseconds (IERS Bulletin A). |value| <= 1.

*bpn_node_interval_s* = 600.0
	Interval between cached bias-precession-nutation matrices, seconds; interpolated between
	nodes. > 0 and <= 86400.

# [estimator]

*aberration* = "annual"
	Annual aberration correction of the inertial frame: "annual" or "none" (compare raw
	attitudes, as in the paper).

*outlier_gate_arcsec* = 300.0
	A sample whose error relative to the fixed frame exceeds this is rejected as _outlier_. > 0.

*startup_samples* = 5
	Samples that must agree before the fixed frame is trusted at start-up. 1 to 10000.

*windows_s* = [600.0, 3600.0]
	Rolling windows, seconds: figures are also published over the last N seconds for each
	entry. At least one; each > 0 and at most 1e7; no duplicates.

*earth_rate_tolerance* = 1e-3
	The measured rotation rate may differ from the Earth's by at most this fraction before the
	check is reported failed. > 0 and < 1.

# [tracker]

*quaternion_order* = "scalar-first"
	Order of the four quaternion numbers: "scalar-first" or "scalar-last".

*quaternion_direction* = "inertial-to-body"
	What the quaternion rotates: "inertial-to-body" or "body-to-inertial".

*inertial_frame* = "gcrs"
	The inertial frame of the quaternion: "gcrs" or "j2000" (mean J2000; the frame bias is then
	applied exactly).

*detector_temp_formula* = "linear"
	How the telemetry's detector temperature becomes deg C: "linear" (scale \* raw + offset) or
	"cosmos" (the COSMOS driver's (raw >> 4) / 16). The sky cannot decide it (docs/protocol.md).

*detector_temp_scale_degC_per_count* = 0.1, *detector_temp_offset_degC* = 0.0
	The linear detector reading. The scale must not be 0.

*processor_temp_formula* = "linear"
	The processor temperature: "linear" or "cosmos" (25 + (raw - 0x32) \* 1.5).

*processor_temp_scale_degC_per_count* = 1.0, *processor_temp_offset_degC* = 0.0
	The linear processor reading (raw units by default; no figure uses it).

# [protocol]

NSP link parameters; change them only against the vendor ICD or the unit's configuration.

*host_address* = 0x11
	Host (our) address, byte.

*tracker_address* = 0x0E
	Star tracker address, byte; must differ from *host_address*.

*go_flags* = 0x2F
	GO flags sent with COMBINATION, byte: 0x01 ON | 0x02 LOAD_NAND | 0x04 NOT_OFF | 0x08
	COMMAND | 0x20 NO_RESET.

*selection* = 0x01F
	Result selection for COMBINATION, 24 bits: 0x001 sequence | 0x002 return code | 0x004
	quaternion | 0x008 angular velocity | 0x010 epoch | 0x020 hardware telemetry.

*valid_mask* = 0x40
	Return-code bits that must all be set for a solution to be valid, 32 bits.

*init_address* = 0x00002000
	Application start address sent with INIT, 32 bits.

*max_data_bytes* = 2048
	Longest data field accepted in a frame, bytes. 16 to 65536.

*latency_ns* = 0
	Constant added to every time tag, nanoseconds. Within +-1 s.

*image_base_offset* = 0
	Reply-chunk offset at which the result image starts, bytes, -64 to 64: a field documented at
	offset F arrives at chunk offset F + *image_base_offset*. The COSMOS driver implies -2 or +2;
	*nightsky-probe*(1) decides it.

*init_to_ping_delay_ms* = 10.0
	Wait after the INIT reply (or its timeout) before the PING, milliseconds, 0 to 10000.

# [acquisition]

*device* = ""
	Serial device of the tracker link (prefer _/dev/serial/by-id/..._; *nightskyd --list-ports*
	lists them). Empty: *--device* must give it.

*baud* = 115200
	Line speed (8N1, no flow control), a standard rate from 1200 to 4000000.

*poll_interval_s* = 0.5
	COMBINATION request period, seconds. 0.01 to 3600.

*reply_timeout_s* = 1.0
	A request without a complete reply after this is counted as _timeout_ (or _crc_). 0.001 to
	60 s.

*send_init* = true
	Send INIT at start-up, before PING.

*silence_warning_s* = 10.0
	Seconds without a valid reply from the tracker (a decoded reply frame: solution, NACK or
	PING answer) while the port is open before *nightskyd* logs one warning; when the tracker
	answers again it logs one line with the silent duration. The status reply shows the
	silence (_acquisition.tracker_silent_s_). 0.1 to 86400. A gap of 5 s or more in which
	*nightskyd* itself did not run (SIGSTOP, a paused virtual machine) is logged as a host stall
	(_acquisition.host_stalls_), not as a silent tracker, and is not counted as silence.

*align_to_utc* = false
	Poll on a grid aligned to UTC: every COMBINATION request at a whole multiple of
	*poll_interval_s* in UTC (the system clock, e.g. 21:00:00.0, 21:00:00.5, ... for 0.5 s), so
	that several *nightskyd* instances (several trackers on one mount, on one host or on hosts
	with disciplined clocks) request at the same instants and their samples pair to within the
	link latency (*nightsky-replay --joint*). The first slot after the PING reply is the next
	multiple; every slot re-reads the clock, so a clock step moves the grid with it after one
	slot. Default *false* when the key is absent, so that an existing configuration keeps its
	older behaviour (the grid starts when the PING is answered, at an arbitrary phase); the
	shipped _nightsky.toml_ and *nightsky-probe*'s fragment set *true*, so new configurations
	poll on the UTC grid.

# [daemon]

*state_dir* = "/var/lib/nightsky"
	Directory for the session directories and the _current_ link (under systemd,
	*--state-dir* gives _/var/lib/nightsky/<instance>_).

*socket* = ""
	Control socket path. Empty: _$RUNTIME_DIRECTORY/nightsky.sock_ under systemd. At most 107
	bytes.

*fsync_interval_s* = 5.0
	The capture is fsync'd at least this often, seconds. 0.01 to 3600.

*stats_interval_s* = 10.0
	_stats.json_ is rewritten (atomically) this often, seconds. 0.1 to 3600.

*max_clients* = 32
	Most control-socket clients at once. 1 to 1024. The last slot is kept for the daemon's uid
	and root, so other users' connections cannot lock the owner out.

*max_request_bytes* = 4096
	Longest control request line, bytes. 64 to 1048576.

*client_queue_bytes* = 1048576
	Per-client output queue, bytes; a client that lets more pile up is dropped. 65536 to
	1073741824.

*client_idle_timeout_s* = 600.0
	A client that sends nothing for this long is closed (watchers excepted), seconds; so is any
	client, watchers included, whose queued output has not moved for this long (it stopped
	reading). 0.1 to 604800 (a week).

*mark_burst* = 10.0, *mark_rate_hz* = 1.0
	*nightskyctl mark* per connection: a burst of this many marks, then this many per second;
	more are refused with an error and counted. Burst 1 to 1e6, rate 0.001 to 1e6.

*mark_total_burst* = 30.0, *mark_total_rate_hz* = 5.0
	The same for all connections together.

*max_marks_per_session* = 2000
	Most marks in one session (resumed ones included; a mark record is at most ~260 bytes of
	capture). 1 to 1e7.

# [session]

*new_night_after_gap_s* = 10800.0
	A sample that passes every check before the estimator (a complete reply, a valid solution,
	the clock rule; the outlier gate is not asked) at least this long after the previous such
	sample closes the session and starts a new one: a new night, with that sample as its first.
	_current_ moves to it, *nightskyctl stats* answers for it, and the finished session's
	capture is compressed to _capture.zst_ in the background. Seconds, >= 0; 0 = never (one
	session for as long as the daemon runs). Default 3 h: longer than the clouds a night is kept
	through, shorter than a day (the tracker has no valid solution in daylight).

*new_night_at_sun_altitude_deg* (unset: off)
	For a site where the tracker keeps solving at dawn, so that the day is no gap: the first
	such sample after the Sun set through this altitude (a descending crossing, i.e. dusk)
	since the previous such sample also starts a new session. A night then runs from one dusk to
	the next; either rule starts a new night, and a dusk inside a gap starts one night, not two.
	Degrees, the Sun's geometric altitude (no refraction: sunset is about -0.8), between -18 and
	+5: e.g. -6 (civil dusk), -12 (nautical), -18 (astronomical). Needs *site.latitude_deg* and
	*site.longitude_deg*. Where the Sun does not get that low (high latitudes in summer), only
	the gap rule splits. The Sun's altitude comes from ERFA (eraEpv00, the Earth's orientation
	of *[earth]*) on a 60 s grid, to better than 0.003 deg; the crossing time to better than 0.2 s
	(_docs/method.md_, "Nights").

# [site]

Where the tracker stands. Read only for *session.new_night_at_sun_altitude_deg*: no figure
depends on the site. Neither key has a default.

*latitude_deg*
	Geodetic (WGS84) latitude, degrees, north positive, -90 to 90.

*longitude_deg*
	Longitude, degrees, east positive, -180 to 360.

# [clock]

*check_interval_s* = 2.0
	The kernel clock-discipline state (adjtimex, read-only) is checked this often, seconds. 0.1
	to 3600.

*max_error_s* = 1e-3
	Samples are rejected as _clock_ while the kernel's estimated error exceeds this, seconds.
	> 0, at most 86400.

*require_sync* = true
	Also reject samples as _clock_ while the kernel says the clock is unsynchronised.

*pps_device* = ""
	PPS device to monitor (RFC 2783), e.g. "/dev/pps0". Empty: none.

*step_threshold_s* = 0.5
	A change of the wall clock (CLOCK_REALTIME) against the monotonic clock (CLOCK_BOOTTIME)
	larger than this between two reads is a clock step: logged at warning, written to the
	capture as a _clock_step_ event, and the night's figures are computed per clock segment
	(docs/clock.md). 0.001 to 3600.

# [export]

Figures for other tools (_docs/monitoring.md_).

*prometheus_textfile* = ""
	A Prometheus textfile for node-exporter's textfile collector
	(*--collector.textfile.directory*): *nightskyd* rewrites it every *stats_interval_s*
	(a temporary file in the same directory, renamed over it; mode 0644) with
	*nightsky_samples_total*, *nightsky_error_std_arcsec*, *nightsky_verdict*,
	*nightsky_clock_synchronised*, *nightsky_device_connected* and
	*nightsky_last_sample_age_seconds*. The path must end in _.prom_. A symlink is followed; a
	FIFO, device or directory is refused at start-up (exit 73). Empty: off.

# [spec]

The tracker's specified relative accuracy, 1 sigma, arcseconds, for the pass/fail comparison.

*cross_boresight_1sigma_arcsec* = 5.0
	Cross-boresight (about X and Y). > 0.

*boresight_1sigma_arcsec* = 55.0
	About the boresight (+Z, roll). > 0.

# EXIT STATUS

The programs that read this file exit 78 (EX_CONFIG) when it is invalid and 66 (EX_NOINPUT)
when it does not exist; see each program's page for the full table.

# SEE ALSO

*nightskyd*(8), *nightsky-replay*(1), *nightsky-report*(1)
