nightsky-sim(1) "nightsky" "User Commands"

# NAME

nightsky-sim - a simulated Sinclair ST-16RT2 star tracker

# SYNOPSIS

*nightsky-sim* *capture* *-o* _FILE_ [*--truth* _FILE_] [*--duration-s* _S_] [*--no-split-reads*] [*--session-id* _ID_] [_MODEL OPTIONS_]

*nightsky-sim* *pty* [*--link* _PATH_] [_PTY OPTIONS_] [_MODEL OPTIONS_]

*nightsky-sim* *capture* *--trackers* _N_ *-o* _FILE_ [_MOUNT OPTIONS_] [_MODEL OPTIONS_]

*nightsky-sim* *pty* *--trackers* _N_ [*--link* _PATH_] [*--truth* _FILE_] [_MOUNT OPTIONS_] [_MODEL OPTIONS_]

# DESCRIPTION

*nightsky-sim* simulates a star tracker on a fixed mount watching the turning sky, with the
noise and link faults of the model options. *capture* writes a simulated night as a capture file
(the format *nightskyd*(8) writes and *nightsky-replay*(1) reads) with a JSON sidecar of the
injected truth; *pty* serves the NSP protocol live on a pseudo-terminal, for *nightskyd* to
poll. Runs are repeatable for a given *--seed*.

# COMMANDS

*capture*
	Write a simulated night as a capture file.

*pty*
	Serve the protocol live on a pseudo-terminal until *--duration-s* or SIGTERM/SIGINT.

# CAPTURE OPTIONS

*-o*, *--out* _FILE_
	Capture file to write (required), beside its target and renamed over it. A symbolic link is
	followed; a FIFO, socket, device or directory is refused (exit 73) before the night is
	simulated. _-_ writes the capture to standard output (for *nightsky-replay -*).

*--truth* _FILE_
	JSON sidecar with the injected truth, written by the same rule. Default _FILE_.truth.json;
	with *-o -*, none unless given.

*--duration-s* _S_
	Length of the night, seconds. Default 3600.

*--no-split-reads*
	Deliver each reply in one read (by default replies arrive in pieces, as a USB adapter
	delivers them).

*--session-id* _ID_
	Open the capture with a session event carrying this id, as nightskyd writes it. Captures
	with the same id are one night of a campaign (*nightsky-replay --campaign*): a night split
	over several files.

# PTY OPTIONS

*--link* _PATH_
	Symbolic link to the pty slave (replaced atomically, removed at exit).

*--duration-s* _S_
	Run time, seconds; 0 (the default) runs until SIGTERM or SIGINT.

*--reply-delay-ms* _MS_
	Request-to-reply delay (capped at 0.4 / *--rate-hz*).

*--hangup-after* _S_
	Close the pty after _S_ seconds (the host sees a hang-up).

*--hangup-after-requests* _N_
	Answer _N_ requests, then close the pty when the next request arrives (it is not
	answered). Every reply before the hang-up has been sent, and a host that reads each reply
	before its next request has read them all: the hang-up is placed by the host's traffic, not
	by the clock. The log says "hang-up: closed PATH after N answered requests". Not with
	*--hangup-after*.

*--return-after* _S_
	Open a new pty _S_ seconds after the hang-up and repoint *--link* to it (needs
	*--hangup-after* or *--hangup-after-requests*).

*--return-on-usr1*
	After the hang-up, stay away until the simulator receives SIGUSR1, then open a new pty,
	repoint *--link* to it and print its path (a test can look at the missing link first).
	Not with *--return-after*. Without either, the device does not come back.

The link is removed before the pty is closed, so a host that sees the hang-up finds the link
already gone; a new pty never reuses the hung-up one's path.

*--garbage-after* _S_, *--garbage-bytes* _N_
	Send a burst of _N_ random bytes (no FEND) after _S_ seconds.

*--stall-after* _S_ | *--stall-after-requests* _N_, *--stall-s* _S_ | *--stall-requests* _M_
	Stop answering (requests are read and ignored) after _S_ seconds, or once _N_ requests
	have been answered (_N_ = 0: from the start); for *--stall-s* seconds, or until _M_
	requests have been ignored. A stall needs one start and one length; the log says
	"stall: not answering ..." and "stall over: answering again (K requests ignored)".

# SEVERAL TRACKERS ON ONE MOUNT

*--trackers* _N_ (2 to 16) simulates one mount carrying _N_ trackers (docs/method.md section 11):
each with its own mounting and white noise and its own seed (noise and fault draws), all moved
by the common mount motion: a thermal tilt (a sinusoid about east, one in quadrature about north,
one about up) plus a random walk per east/north/up axis, and the host clock's rate error (a tag
late by _r_ (_t_ - _t0_) turns the mount by -w _r_ (_t_ - _t0_) about the Earth's axis). The
other model options (site, faults, conventions, rate) apply to every tracker.

*capture --trackers* _N_ writes _FILE_.1.cap ... _FILE_.N.cap (the index before the extension),
each with its own sidecar, and the mount's truth (*--truth*, default _FILE_.truth.json).

*pty --trackers* _N_ serves the same mount live from one process on _N_ pseudo-terminals, the
motion's epoch at start-up, evaluated at each request's true arrival time (the host's clock less
*--clock-offset-s* and the rate error), so the common part is the same for every tracker at the
same instant. It prints the _N_ slave paths at start-up, one a line in tracker order, after
making *--link* _PATH_.1 ... _PATH_.N (the index before an extension, as for *capture*; removed at exit). At a clean stop (*--duration-s*, SIGTERM,
SIGINT) it writes the mount's truth to *--truth* _FILE_ (none without it): the same document as
*capture --trackers* writes, over the requests it answered, with _"mode": "pty"_ and per tracker
its _pty_, _link_ and _injected_ counts. The link faults (*--hangup-after*, *--garbage-after*,
*--stall-after* and their companions) are one tracker's and are refused with *--trackers* (exit
64); *--truth* and every mount option without *--trackers* _N_ >= 2 too.

*--tracker-noise-arcsec* _X1 Y1 Z1 X2 ..._
	White error per body axis, 3 _N_ values. Default: *--noise-arcsec* for every tracker.

*--tracker-roll-deg*, *--tracker-elevation-deg*, *--tracker-azimuth-deg* _DEG..._
	_N_ values each. Defaults: *--roll-deg* + 40 _k_; *--elevation-deg*, 1.5 deg lower for
	every tracker after the first; *--azimuth-deg* + 120 _k_ (co-aligned boresights, rolls 40 deg
	apart). A list of another length is a usage error (exit 64).

*--mount-tilt-arcsec* _E N U_, *--mount-tilt-period-s* _S_
	The thermal tilt's amplitudes and period. Default 3 2 0, 21600 s.

*--mount-walk-arcsec-per-sqrt-h* _A_
	The random walk per east/north/up axis (steps every second). Default 1.

*--clock-rate-ppm* _R_
	The host clock's rate error, common to every tracker. Default 0.5.

# MODEL OPTIONS

*--start* _TIME_
	UTC start of the night (ISO 8601). Default 2026-12-18T19:00:00Z. Capture mode only, like
	*--gap-start-s*, *--gap-s* and *--leap-midnight*: a live *pty* night is timed by the host's
	clock, and *pty* refuses them (exit 64).

*--rate-hz* _HZ_
	COMBINATION requests per second, in (0, 50]. Default 2.

*--latitude-deg* _DEG_, *--longitude-deg* _DEG_
	Site geodetic latitude and longitude (east positive). Default 35.7, 51.4.

*--azimuth-deg* _DEG_, *--elevation-deg* _DEG_, *--roll-deg* _DEG_
	Boresight azimuth, elevation (90 = zenith) and roll about the boresight. Default 0, 90, 0.

*--noise-arcsec* _X_ _Y_ _Z_
	White error, 1 sigma per body axis, arcseconds. Default 5 5 55.

*--slow-arcsec* _X_ _Y_ _Z_, *--slow-period-s* _S_
	Slow sinusoidal error amplitude per axis, and its period (default 7200 s).

*--drift-arcsec-per-h* _X_ _Y_ _Z_
	Mount drift: the body turns at a constant rate relative to the ground, per body axis,
	arcseconds per hour. Default 0 0 0.

The error classes of docs/method.md section 10 can each be injected. On a fixed mount the stars
cross one pixel in tau_px = pixel scale / (7.2921e-5 rad/s x cos Dec) and the field in
tau_fov = field / (7.2921e-5 rad/s x cos Dec) (Dec: the boresight's declination; for the ST-16RT2's
27.8"/pixel and 15 degrees at Dec 38.7 degrees, 2.43 s and 4620 s). Choose the periods inside the
bands: the pixel band is tau_px / 4 to 10 tau_px, the FOV band 10 tau_px to tau_fov. The sidecar
records the sample std of each injected component (_injected_std_arcsec_), the truth the classes
recover.

*--pixel-arcsec* _X_ _Y_ _Z_, *--pixel-period-s* _S_
	Pixel (high-frequency) spatial error: a sinusoid of this amplitude (peak, arcseconds) per
	axis and period (default 7 s). Default amplitude 0 0 0.

*--fov-arcsec* _X_ _Y_ _Z_, *--fov-period-s* _S_
	FOV (low-frequency) spatial error: a sinusoid of this amplitude per axis and period
	(default 1500 s). Default amplitude 0 0 0.

*--thermal-arcsec-per-degC* _X_ _Y_ _Z_
	Thermo-elastic error: this many arcseconds per degree Celsius of detector temperature
	change since the first sample, per axis. Implies *--telemetry*, so that the capture holds
	the temperature it follows. Default 0 0 0.

*--temp-profile* _cooling_|_sine_|_ramp_
	The detector temperature over the night, reported in the hardware telemetry (signed 16 bit,
	0.1 degrees Celsius per count). _cooling_ (default): from *--temp-start-degC* (default 12)
	toward *--temp-end-degC* (default 2) with the time constant *--temp-time-constant-s*
	(default 10800). _sine_: *--temp-start-degC* plus *--temp-amplitude-degC* times the sine of
	the time over *--temp-period-s* (default 7200). _ramp_: *--temp-start-degC* plus
	*--temp-rate-degC-per-h* per hour.

*--gap-start-s* _S_, *--gap-s* _S_
	No requests for *--gap-s* seconds from *--gap-start-s* seconds after *--start* (clouds, a
	host stall). Default 0: no gap.

*--leap-midnight* _TIME_
	Capture mode: the 0h UTC that follows an inserted leap second inside the night (for
	example 2017-01-01T00:00:00Z; it must be one in ERFA's table, else exit 64). Requests are
	made at true instants; the tag of one made during 23:59:60 repeats 23:59:59, as Linux's
	clock does, and every later tag is 1 s behind the true elapsed time.

*--outliers*, *--invalid*, *--crc*, *--timeouts*, *--nacks*, *--junk* _P_
	Probabilities, in [0, 1], of a misidentified solution, a non-consistent solution, a
	corrupted reply byte, a dropped reply, a NACK, junk bytes before a reply. Default 0.

*--max-chunk* _N_
	Image bytes per reply frame (0: one frame).

*--aberration* _annual_|_none_
	Annual aberration in the observations. Default _annual_.

*--quaternion-order* _scalar-first_|_scalar-last_, *--quaternion-direction* _inertial-to-body_|_body-to-inertial_, *--inertial-frame* _gcrs_|_j2000_
	The quaternion convention the simulated tracker reports in.

*--image-base-shift* _N_
	Send the result image at chunk offset _N_ (bytes, -64 to 64; default 0): a tracker as the
	COSMOS driver's decoders read it (-2 or +2). Read it with *protocol.image_base_offset* = _N_.

*--temperature-formula* _linear_|_cosmos_
	How the telemetry encodes temperatures: _linear_ (0.1 deg C per count, the default) or
	_cosmos_ (detector (raw >> 4) / 16, processor 25 + (raw - 0x32) \* 1.5 deg C).

*--nack-go-flags* _BYTE_...
	NACK every COMBINATION whose GO byte is one of these (e.g. _0x2F_: a tracker that refuses
	NOT_OFF, as the COSMOS agent found; it ACKs 0x0B).

*--init-boot-ms* _MS_
	A slow INIT: requests that arrive within _MS_ milliseconds after an INIT are not answered.

READ_RESULT (0x0D) is answered as docs/protocol.md describes: the request's u16 address and u16
length select bytes of the stored result image (the last COMBINATION's), sent in chunks that echo
0x0D; a request of another length is NACKed.

*--clock-offset-s* _S_
	Constant host clock offset.

*--dut1-true-s* _S_
	True UT1-UTC of the simulated sky.

*--telemetry*
	Select hardware telemetry (detector temperature).

*--ident* _TEXT_
	The identification string of the PING reply, sent as the bytes given (not necessarily
	UTF-8, to test what a tracker may send: *--ident* $'ST-16RT2 \\xff\\xfe' in bash).
	Default "ST-16RT2 nightsky-sim 1.0".

*--seed* _N_
	Random seed. Default 1.

# OTHER OPTIONS

*--version*
	Print "nightsky-sim <version>" and exit.

*-h*, *--help*
	Print the options and exit (after a command: that command's options).

# EXIT STATUS

The same table for every nightsky program (sysexits(3)):

*0*
	The capture was written; *pty* stopped at *--duration-s* or by a signal; *--help*,
	*--version*.

*64* (EX_USAGE)
	Command line usage error: an unknown option, a bad model value, no command or an unknown
	one (the commands are listed).

*73* (EX_CANTCREAT)
	The capture or its *--truth* sidecar cannot be written, or names a FIFO, socket, device or
	directory; *pty*: the *--link* cannot be
	created (e.g. _PATH_ exists and is not a symbolic link); *pty --trackers*: the *--truth*
	file names a FIFO, socket, device or directory (checked at start-up) or cannot be written.

*74* (EX_IOERR)
	*pty*: the pseudo-terminal cannot be opened.

# EXAMPLES

	nightsky-sim capture -o night.cap --duration-s 36000 --crc 0.002
	nightsky-sim pty --link ~/startracker &
	nightskyd --device ~/startracker --state-dir ~/nightsky-state
	nightsky-sim pty --trackers 3 --link ~/mount --truth ~/mount.truth.json &

The state directory is a private one (in the home directory, not under _/tmp_, where another
user could have made it first: *nightskyd* refuses a state directory that is not its user's,
nightskyd(8)).

# SEE ALSO

*nightsky-probe*(1), *nightsky-replay*(1), *nightskyd*(8)
