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

Under systemd, the template unit *nightsky@.service* runs one daemon per device; the instance is
the device's name under _/dev_:

	systemctl enable --now nightsky@ttyUSB0

It runs as the system user _nightsky_, keeps its state in _/var/lib/nightsky/<instance>/_
(the latest session: _/var/lib/nightsky/<instance>/current/_), its socket in
_/run/nightsky/<instance>/nightsky.sock_, and reads _/etc/nightsky/nightsky.toml_.

Logs go to standard error (the journal under systemd). The daemon reports READY to systemd once
the port is open and the socket bound, and pets the watchdog from its main loop.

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

# EXIT STATUS

The same table for every nightsky program (sysexits(3)):

*0*
	Stopped by SIGTERM or SIGINT; *--list-ports*, *--help*, *--version*.

*1*
	Could not start: the device does not exist or is busy, the state directory is in use by
	another nightskyd, the control socket cannot be bound.

*64* (EX_USAGE)
	Command line usage error: an unknown option, a missing argument; no device given (neither
	*--device* nor *acquisition.device*).

*66* (EX_NOINPUT)
	The *--config* file does not exist.

*73* (EX_CANTCREAT)
	*export.prometheus_textfile* names a FIFO, socket, device or directory, or a missing or
	read-only directory: refused at start-up, before any session is made.

*74* (EX_IOERR)
	The event loop failed while running; *--list-ports* could not list the ports.

*78* (EX_CONFIG)
	The configuration is invalid: unknown keys, wrong types, values out of range (all are
	listed).

*nightsky@.service* restarts the daemon on failure except after 64 and 78
(_RestartPreventExitStatus=64 78_), which need someone to edit the unit or the configuration.

# FILES

_/etc/nightsky/nightsky.toml_
	The configuration the unit passes with *--config* (a conffile of the Debian package).

_/var/lib/nightsky/<instance>/current/capture_
	The current session's capture: every byte of the link, replayable by *nightsky-replay*(1).

_/var/lib/nightsky/<instance>/current/stats.json_
	The figures, rewritten atomically every *daemon.stats_interval_s*.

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
