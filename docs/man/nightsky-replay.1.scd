nightsky-replay(1) "nightsky" "User Commands"

# NAME

nightsky-replay - star-tracker relative accuracy from captured serial streams

# SYNOPSIS

*nightsky-replay* [_OPTIONS_] _CAPTURE_...

*nightsky-replay* *--campaign* [*--json*] [*--jobs* _N_] [_OPTIONS_] _CAPTURE_|_SESSION_DIR_...

*nightsky-replay* *--joint* [*--json*] [*--max-skew-s* _S_] [_OPTIONS_] _INPUT_ _INPUT_...

*nightsky-replay* *--campaign* *--joint* [*--json*] [*--max-skew-s* _S_] [_OPTIONS_] _STATE_DIR_ _STATE_DIR_...

# DESCRIPTION

*nightsky-replay* feeds the records of each capture file (format v1, as *nightskyd*(8) and
*nightsky-sim*(1) write them), in order, through the same decoder and estimator as the daemon,
and prints the figures: the samples accepted and rejected by reason, the error statistics per
axis in arcseconds (mean, rms, std, 3-sigma, max), the cross-boresight figures and the
Earth-rate check. With the daemon's configuration it reproduces the live figures exactly; other
options re-run the night with other choices.

A _CAPTURE_ is a file (plain or zstd-compressed), _-_ for standard input, or a session directory
of *nightskyd*(8): its _capture_, else its _capture.zst_ (after a crash during archiving both may
be there; the night is read once). A compressed file is decompressed on a second thread, ahead
of the replay, so on a machine with a free core it replays about as fast as the plain file.

With *--campaign* the inputs are the nights of a campaign: capture files (plain or _.zst_),
session directories (_<state>/<session-id>/_ with _capture_ or _capture.zst_) or state
directories (every session directory in them; the _current_ link is not followed). Captures
whose session events carry the same id are one night (a night split over files), replayed in
time order; different sessions are different nights. The nights are replayed in parallel, one
per worker thread, each with the configuration recorded in its own capture (or *--config* and
the flags, for every night), and each night's figures are those of a replay of that night alone.
(With at least as many nights as cores, each worker decompresses its own night: the cores are
already busy.)
Without *--json* a line per night and the campaign summary are printed; with *--json* the
document nightsky-campaign/1 (docs/campaign-json.md).

With *--joint* the inputs are one night of several trackers on one mount, one capture or session
directory per tracker: their accepted samples are paired within *--max-skew-s*, and each
tracker's own noise, the common part and the pair figures are printed (docs/method.md section
11; *--json*: nightsky-joint/1, docs/joint-json-extensions.md). With *--campaign --joint* the
inputs are one state directory per tracker: each is grouped into nights as a campaign is, the
nights of different trackers whose spans overlap are replayed together, and the joint figures
are printed per night (*--json*: nightsky-joint-campaign/1); a night no other tracker overlaps is
listed as unpaired, with the reason. A tracker's sessions less than 6 h apart (a restart, a reset,
*new-session* in the night) are one night of that tracker, replayed as one input; the document
names the sessions that made each tracker's night.

# OPTIONS

*--config* _FILE_
	TOML configuration (*nightsky.toml*(5)). Flags override it.

*--aberration* _annual_|_none_
	Annual aberration correction of the inertial frame. Default _annual_.

*--quaternion-order* _scalar-first_|_scalar-last_
	Order of the tracker's quaternion numbers. Default _scalar-first_.

*--quaternion-direction* _inertial-to-body_|_body-to-inertial_
	What the quaternion rotates. Default _inertial-to-body_.

*--inertial-frame* _gcrs_|_j2000_
	The inertial frame the quaternion refers to. Default _gcrs_.

*--outlier-gate-arcsec* _A_
	Outlier gate, arcseconds. Default 300.

*--set* _SECTION.KEY=VALUE_
	Override one configuration key (repeatable), over the recorded configuration or *--config*:
	a night recorded under a wrong reading of the tracker is decoded again under the right one,
	e.g. *--set tracker.quaternion_order=scalar-last*, *--set protocol.image_base_offset=-2*.
	The value is a TOML value; a bare word is read as a string. Checked like the same key in a
	file (exit 78).

*--samples-csv* _FILE_
	Also write every sample with its errors to _FILE_ (CSV). The file is written beside its
	target and renamed over it (a failure leaves the previous one as it was); a symbolic link
	is followed to its target, which is replaced; a FIFO, socket, device or directory is
	refused (exit 73) before the replay. _-_ writes the CSV to standard output, and the summary
	(or *--json* document) then goes to standard error.

*--json*
	Print the stats document (nightsky-stats/1) instead of the summary.

*--campaign*
	Replay the inputs as the nights of a campaign (see DESCRIPTION and CAMPAIGN EXIT STATUS).
	Not with *-* or *--samples-csv*.

*--jobs* _N_
	With *--campaign*: the number of worker threads. Default: one per core.

*--joint*
	Several trackers of one mount (see DESCRIPTION): at least two inputs, not _-_ or
	*--samples-csv*. Fewer than 2 paired epochs is exit 65.

*--max-skew-s* _S_
	With *--joint*: the largest difference between the trackers' time tags within one paired
	epoch. Default: half the longest poll period.

*--no-progress*
	Never draw a progress bar (one is drawn on a terminal for captures over 20 MiB).

*--version*
	Print "nightsky-replay <version>" and exit.

*-h*, *--help*
	Print the options and exit.

# EXIT STATUS

The same table for every nightsky program (sysexits(3)):

*0*
	The figures were printed; *--help*, *--version*.

*1*
	The measured result is a failure: the Earth-rate check failed (the figures are printed
	too, and the reason on standard error).

*64* (EX_USAGE)
	Command line usage error: an unknown option, a missing argument, no capture.

*65* (EX_DATAERR)
	A capture is malformed (the message names the file and line).

*66* (EX_NOINPUT)
	A capture or the *--config* file does not exist.

*73* (EX_CANTCREAT)
	The *--samples-csv* file cannot be written, or names a FIFO, socket, device or directory.

*74* (EX_IOERR)
	A capture cannot be read.

*78* (EX_CONFIG)
	The configuration is invalid, from the file or from a flag that sets a configuration key
	(*--aberration*, *--outlier-gate-arcsec*, ...).

# CAMPAIGN EXIT STATUS

With *--campaign* every night that can be analysed is printed, and the status says whether some
could not: *65* when a night's capture is malformed, truncated or corrupt (or its recorded
configuration cannot be read), else *66* when a night's input does not exist (a missing file, a
session directory without *capture* or *capture.zst*), else *74* when one cannot be read, else
*1* when a night's Earth-rate check failed, else *0*. Each failed night is listed with its
reason (the reader's message, naming the file and the line or compressed byte offset), in the
output and on standard error. *64* and *78* keep their meaning (a bad command line, a bad
*--config* or flag: no night is replayed).

With *--campaign --joint* the same order holds (65 over 66 over 74) for the joint nights and the
inputs: a joint night with fewer than 2 paired epochs is 65; a night without a partner is not an
error.

# EXAMPLES

	nightsky-replay /var/lib/nightsky/ttyUSB0/current/capture
	nightsky-replay --aberration none --json night.cap > stats.json
	nightsky-replay --set tracker.quaternion_order=scalar-last night.cap
	nightsky-replay --campaign --json /var/lib/nightsky/ttyUSB0 > campaign.json
	nightsky-replay --joint /var/lib/nightsky/ttyUSB0/current /var/lib/nightsky/ttyUSB1/current
	nightsky-replay --campaign --joint /var/lib/nightsky/ttyUSB0 /var/lib/nightsky/ttyUSB1

# SEE ALSO

*nightskyd*(8), *nightsky-report*(1), *nightsky-sim*(1), *nightsky.toml*(5)
