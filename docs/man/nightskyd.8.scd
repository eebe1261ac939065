nightskyd(8) "nightsky" "System Administration"

# NAME

nightskyd - star-tracker acquisition service: polls the tracker, captures the link, publishes
figures

# SYNOPSIS

*nightskyd* [*--device* _PATH_] [*--state-dir* _DIR_] [*--config* _FILE_] [*--socket* _PATH_] [*--new-session*] [*-v*]

*nightskyd* *--list-ports*

# DESCRIPTION

*nightskyd* is the service left running all night. It speaks the NSP protocol of a Sinclair
ST-16RT2 star tracker on a serial line (RS-485 through a USB adapter), sends a COMBINATION
request on a fixed grid, time-tags every reply against the system clock (which should be
disciplined by GPS and PPS, see _clock.md_ in the documentation), records every byte of the link
in the session's capture file, and publishes rolling relative-accuracy figures on a local
control socket (*nightskyctl*(1)) and in _stats.json_.

Each run is a session: a directory _STATE_DIR_/<UTC start>/ holding _capture_ and _stats.json_,
with _STATE_DIR_/current a symbolic link to the latest one. A restarted daemon resumes the
session _current_ names (replaying its capture) unless *--new-session* is given.

A capture is durable from its first byte: a session is begun only once its capture's header is
written and fsynced (on a full disk the start fails with 73 and leaves no session behind, and a
later start, once there is space, records normally). A capture that recorded nothing (empty, or
a torn header such as _# nights_, left by an older version or a crash) is resumed by writing its
header again. A session whose capture cannot be replayed (malformed further on, unreadable) is
not resumed and nothing is appended to it: the daemon logs an error naming it ("cannot resume
session ...: ...; the session is left as it was and a new one is started") and records into a
new session, so a broken night never becomes a restart loop under systemd; the old session is
then a finished one, archived losslessly like any other.

The state directory is the daemon's alone. Before anything is created or written, it must be a
directory owned by the daemon's user and writable by no one else, and every entry in it and in
its session directories must be owned by that user and must not be a symbolic link, except
_current_, which must name a session directory beside it by a plain name. A planted link
(_.lock_, _current_ pointing elsewhere, _current/capture_, _stats.json.tmp_) or another user's
file is refused with 73 and a message naming it; every file there is also opened with
O_NOFOLLOW. Use a private directory (not one under _/tmp_ that another user could have made).

Left for weeks, the daemon keeps one session per night by itself: when a usable sample comes
after *session.new_night_after_gap_s* (default 3 h) without one, the session is closed (its final
_stats.json_ written) and a new one started, whose first sample is that one; the log says
"new night: session ...". With *session.new_night_at_sun_altitude_deg* and the *[site]*, the
first usable sample after the Sun set through that altitude starts a new night too (for a tracker
that keeps solving at dawn). The new session's capture begins with a PING, so that it holds the
tracker's identification. *nightskyctl sessions* lists the nights.

A finished session (closed at a new night or by *new-session*, or found at start-up not yet
archived) is compressed in a background thread at the lowest CPU and I/O priority: _capture_
becomes _capture.zst_ (zstd), written as _capture.zst.tmp_, fsynced, read back and compared with
_capture_, renamed, and only then _capture_ removed; the log gives the sizes, ratio and time. A
crash at any moment leaves _capture_, or a complete verified _capture.zst_, or both (read once:
*nightsky-replay* and *nightsky-report* given the session directory read _capture_ if present,
else _capture.zst_); the next start finishes the job. A full disk leaves _capture_ untouched.
The current session is never archived, and an archived session is never resumed.

Under systemd, the template unit *nightsky@.service* runs one daemon per device; the instance is
the device's name under _/dev_:

	systemctl enable --now nightsky@ttyUSB0

It runs as the system user _nightsky_, keeps its state in _/var/lib/nightsky/<instance>/_
(the latest session: _/var/lib/nightsky/<instance>/current/_), its socket in
_/run/nightsky/<instance>/nightsky.sock_, and reads _/etc/nightsky/nightsky.toml_.

Logs go to standard error. When that is the journal (*$JOURNAL_STREAM* names standard error's
device and inode, as systemd sets it; *systemd.exec*(5)), each line starts with its sd-daemon
priority (_<3>_ error, _<4>_ warning, _<6>_ info, _<7>_ debug) and carries no timestamp of its
own (the journal adds one), so that *journalctl -p warning -u nightsky@ttyUSB0* finds the
warnings. Every line of a start-up failure (a usage error, a missing *--config* file, a
configuration error, an output or a device that cannot be used) is at error priority, so that
*journalctl -p err -u nightsky@ttyUSB0* says why a start failed. Otherwise lines are
"[date time] [nightskyd] [level] message". The daemon reports READY to systemd once the port is
open and the socket bound, its figures as STATUS (ending "stopping" at a normal stop, "device
lost" while the device is away), and pets the watchdog from its main loop.

Before it creates or resumes a session, the daemon checks everything that can fail at start-up,
in this order: the socket path (at most 107 bytes); that the state directory, if it exists, is a
writable directory and no other nightskyd holds it (asked without creating or writing anything);
the device, opened and locked as the serial port it keeps (missing: 66; a regular file, a
directory or another node that is not a tty, busy, permission denied: 74; the message names the
device); the state directory (created if missing; it must be a writable directory); the control
socket (bound; refused when another process listens on it); and the state-directory lock. A
failed start leaves the state directory as it was: none is created when it did not exist, and an
existing one keeps every byte (no session created, nothing appended to a capture, _current_ not
repointed, _.lock_ not rewritten).

Warnings for the person on watch: the tracker giving no valid reply for
*acquisition.silence_warning_s* (10 s by default) while the port is open is warned about once,
and its return logged with the silent duration (status: _acquisition.tracker_silent_s_); a
clock that fails the clock rule is warned about at start, at each change and again every
10 minutes while it lasts, naming _docs/clock.md_ and *clock.require_sync*. At a stop with the
disk full, the capture records that could not be written are counted in the log
("capture: N records (M bytes) not written: ...") and in the final _stats.json_
(_daemon.capture_dropped_records_).

# OPTIONS

*--device* _PATH_
	Serial device of the tracker link, e.g. _/dev/serial/by-id/..._ or _/dev/startracker_.
	Overrides *acquisition.device*; one of the two is required.

*--state-dir* _DIR_
	Directory for the session directories and the _current_ link. Overrides *daemon.state_dir*
	(default _/var/lib/nightsky_).

*--config* _FILE_
	TOML configuration file (*nightsky.toml*(5)). Command-line flags override it.

*--socket* _PATH_
	Control socket path. Default: *daemon.socket*, else _$RUNTIME_DIRECTORY/nightsky.sock_ under
	systemd, else _STATE_DIR/nightsky.sock_.

*--new-session*
	Start a new session instead of resuming the current one.

*--list-ports*
	List the serial ports (with USB vendor, product and serial number) and exit.

*-v*, *--verbose*
	Debug logging.

*--version*
	Print "nightskyd <version>" and exit.

*-h*, *--help*
	Print the options and exit.

# SIGNALS

*SIGTERM*, *SIGINT*
	Stop: the capture is synced, _stats.json_ written a last time, and the daemon exits 0.

*SIGHUP*
	Logged ("SIGHUP from pid N: the night goes on", with the session, the samples accepted
	and the device state), and _stats.json_ is rewritten at once; acquisition goes on in the
	same session. The configuration is *not* reloaded: restart the daemon to apply a changed
	one. (A closed terminal or ssh session sends SIGHUP to what it started; it must not end
	the night.) The status reply counts them (_signals.hangups_).

# EXIT STATUS

The same table for every nightsky program (sysexits(3)):

*0*
	Stopped by SIGTERM or SIGINT; *--list-ports*, *--help*, *--version*.

*64* (EX_USAGE)
	Command line usage error: an unknown option, a missing argument; no device given (neither
	*--device* nor *acquisition.device*).

*66* (EX_NOINPUT)
	The *--config* file does not exist; the device does not exist.

*73* (EX_CANTCREAT)
	The state directory cannot be created, is not a directory or is not writable, is not the
	daemon's (another owner, writable by group or others) or holds a symbolic link or another
	user's file (see DESCRIPTION); the session directory or its capture cannot be created, or
	the capture's header cannot be written and synced (a full disk: no session is begun).

*73* (EX_CANTCREAT)
	*export.prometheus_textfile* names a FIFO, socket, device or directory, or a missing or
	read-only directory: refused at start-up, before any session is made.

*74* (EX_IOERR)
	The device exists but cannot be opened as a serial port (busy, permission, not a tty: a
	regular file or a directory given as *--device*); the state directory
	is in use by another nightskyd; the control socket cannot be bound (another process
	listens on it); the event loop failed while running; *--list-ports* could not list the
	ports.

*75* (EX_TEMPFAIL)
	The system clock reads a date outside 1970-01-01 to 2200-01-01 UTC (a session is named
	after it, and nanoseconds since 1970 end in 2262): no session is begun until the clock is
	set.

*78* (EX_CONFIG)
	The configuration is invalid: unknown keys, wrong types, values out of range, every interval
	and limit included (all are listed, each with its key); the control socket path is longer
	than 107 bytes.

*nightsky@.service* restarts the daemon on failure except after 64 and 78
(_RestartPreventExitStatus=64 78_), which need someone to edit the unit or the configuration.
A session that cannot be resumed is no failure (a new session is started), so it does not make
the unit restart again and again.

# FILES

_/etc/nightsky/nightsky.toml_
	The configuration the unit passes with *--config* (a conffile of the Debian package).

_/var/lib/nightsky/<instance>/current/capture_
	The current session's capture: every byte of the link, replayable by *nightsky-replay*(1).

_/var/lib/nightsky/<instance>/current/stats.json_
	The figures, rewritten atomically every *daemon.stats_interval_s*, and once more when the
	session closes.

_/var/lib/nightsky/<instance>/<UTC start>/capture.zst_
	A finished session's capture, compressed and verified (read by *nightsky-replay*(1) and
	*nightsky-report*(1) like the plain file, or through the session directory).

_/run/nightsky/<instance>/nightsky.sock_
	The control socket (mode 0660, group _nightsky_).

The file of *export.prometheus_textfile* (*nightsky.toml*(5))
	A Prometheus textfile for node-exporter, rewritten atomically (mode 0644) with _stats.json_;
	see _monitoring.md_ in the documentation.

_/usr/lib/systemd/system/nightsky@.service_, _/usr/lib/sysusers.d/nightsky.conf_
	The unit and its system user.

# SEE ALSO

*nightskyctl*(1), *nightsky-replay*(1), *nightsky-report*(1), *nightsky-sim*(1),
*nightsky.toml*(5), *systemd.service*(5), *sysexits*(3)
