nightskyctl(1) "nightsky" "User Commands"

# NAME

nightskyctl - query a running nightskyd over its local control socket

# SYNOPSIS

*nightskyctl* [*--socket* _PATH_] [*--json*] [*--timeout-s* _S_] _COMMAND_ [_ARGS_]

# DESCRIPTION

*nightskyctl* asks a running *nightskyd*(8) for its current figures and state. The options may
also follow the command.

# COMMANDS

*stats*
	The stats document (nightsky-stats/1) as a table: samples accepted and rejected by reason,
	the error statistics per axis in arcseconds, the Earth-rate check, the marks (their total
	and the last five with their times), the windows.

*status*
	A short summary (at most 20 lines), like *chronyc tracking*: the daemon, the device and
	its link, how long ago the last reply came, whether the tracker is silent (no valid reply
	for *acquisition.silence_warning_s*: for how long and since when, else how many silences
	this run had), the clock's state and estimated error, the
	session (its id, directory and start) and capture, the samples accepted and rejected by
	reason, the standard deviation per axis with its 95 % interval, the verdict, the marks and
	the socket's clients. It asks for *status* and *stats* on one connection. With *--json*:
	the full status document, nothing else.

*watch*
	One line per second until interrupted with Ctrl-C, at most about 120 columns: the time
	(UTC), the samples accepted and rejected, the cross-boresight rms and the z std (arcsec),
	the verdict, "device closed" while the port is, the poll slots missed when there are some,
	and the estimator's decision about the last sample with its error. E.g.
	_20:00:01Z 71106 accepted 894 rejected | xy rms 7.07" z std 55.09" | inconclusive | last
	accepted 6.12"_.

*mark* _TEXT_...
	Annotate the capture and the summary with _TEXT_ (e.g. "covered the baffle"). The daemon
	keeps the text to 200 bytes (invalid UTF-8 as U+FFFD, control characters as spaces) and
	the newest 1000 marks; older ones are counted (*marks_total*, *marks_dropped* in the stats
	document). Each mark is a capture record, so marks are limited: per connection a burst of
	10, then 1 per second; for all clients together a burst of 30, then 5 per second; at most
	2000 in a session (about 0.5 MB of capture). A mark over a limit is refused with an error
	naming the limit and counted (*socket.marks_refused_rate*, *socket.marks_refused_budget* in
	*status*); the limits are the *[daemon]* keys *mark_burst*, *mark_rate_hz*,
	*mark_total_burst*, *mark_total_rate_hz* and *max_marks_per_session* (*nightsky.toml*(5)).

*new-session*
	Start a new session (the daemon's user or root only). The previous one is archived.

*sessions*
	The nights (session directories under the daemon's state directory), oldest first: "\*" for
	the current one, id (the UTC start), first and last sample (UTC), span in hours, samples
	accepted and rejected, verdict, and the capture file (_capture_, or _capture.zst_ once
	archived) with its size. Taken from each session's _stats.json_ (the current one: live),
	read by a thread of the daemon's own that rescans the state directory every 5 s and after
	each new or archived session, and rereads only a _stats.json_ that changed: any number of
	clients asking cannot delay a poll; a finished session's row is at most 5 s old. A session
	without a readable one shows "-" and says why. With *--json*:
	{"class":"sessions","sessions":[{"id","current","first_utc","last_utc","span_s","accepted",
	"rejected","verdict","capture","capture_bytes","archived"},...]}.

# OPTIONS

*--socket* _PATH_
	Control socket. Default: _$NIGHTSKY_SOCKET_, else the one socket under _/run/nightsky/_
	(_/run/nightsky/<instance>/nightsky.sock_); with several daemons running, choose one.

*--json*
	Print the raw JSON replies.

*--timeout-s* _S_
	Connect and reply timeout, seconds (for *watch*: the first reply only). Default 5.

*--version*
	Print "nightskyctl <version>" and exit.

*-h*, *--help*
	Print the options and commands and exit.

# ENVIRONMENT

*NIGHTSKY_SOCKET*
	Control socket, when *--socket* is not given.

# EXIT STATUS

The same table for every nightsky program (sysexits(3)):

*0*
	The reply was printed; *watch* ended by Ctrl-C; *--help*, *--version*.

*64* (EX_USAGE)
	Command line usage error: an unknown option, no command or an unknown one (the commands are
	listed); several control sockets and no *--socket* to choose one.

*66* (EX_NOINPUT)
	No control socket: no daemon runs there.

*74* (EX_IOERR)
	Cannot connect, send or read; no reply within the timeout; the daemon answered with an
	error (e.g. *new-session* not allowed).

# EXAMPLES

	nightskyctl status
	nightskyctl stats
	nightskyctl --socket /run/nightsky/ttyUSB0/nightsky.sock watch
	nightskyctl mark refocused
	nightskyctl sessions

# SEE ALSO

*nightskyd*(8), *nightsky-replay*(1), *nightsky.toml*(5)
