nightsky-report(1) "nightsky" "User Commands"

# NAME

nightsky-report - the night's relative-accuracy figures as one HTML page

# SYNOPSIS

*nightsky-report* [_OPTIONS_] *-o* _FILE_ _CAPTURE_...

*nightsky-report* *--campaign* [*--jobs* _N_] [_OPTIONS_] *-o* _FILE_ _CAPTURE_|_SESSION_DIR_...

*nightsky-report* *--joint* [*--max-skew-s* _S_] [_OPTIONS_] *-o* _FILE_ _CAPTURE_|_SESSION_DIR_ _CAPTURE_|_SESSION_DIR_...

*nightsky-report* *--campaign* *--joint* [*--night-pages*] [*--max-skew-s* _S_] [_OPTIONS_] *-o* _FILE_ _STATE_DIR_ _STATE_DIR_...

# DESCRIPTION

*nightsky-report* replays the captures (as *nightsky-replay*(1) does) and writes the morning
report: one self-contained HTML page (inline SVG and CSS, no scripts, no external resources)
with the night's figures against the specification and the plots they are read by. The page is
written next to _FILE_ and renamed, so a reader never sees half of it and a failure leaves the
previous page as it was.

A _CAPTURE_ is a file (plain or zstd-compressed), _-_ for standard input, or a session directory
of *nightskyd*(8) (its _capture_, else its _capture.zst_; read once).

With *--campaign* the inputs are the nights of a campaign, grouped and replayed as
*nightsky-replay --campaign* does (see *nightsky-replay*(1)), and the page covers them all: a
table with a row per night (date, span, samples accepted and rejected, each axis's std with its
95 % interval, the verdict, the detector temperature range), the trend of the per-night std,
the fixed frame's drift between consecutive nights, and a section per night with its headline
figures or the reason it could not be analysed (docs/report.md).

With *--joint* the inputs are one night of several trackers on one mount, one input per tracker,
replayed and paired as *nightsky-replay --joint* does, and the page shows per tracker the
single-tracker and own std against the specification with their intervals, the verdict on its
own noise beside the single-tracker verdict, the common part through the night and its Allan
deviation, and the inter-boresight angles (docs/report.md).

With *--campaign --joint* the inputs are one state directory per tracker, grouped into joint
nights and replayed as *nightsky-replay --campaign --joint* does, and the page shows the joint
nights (their sessions, paired epochs and the common part's std per axis), per tracker its
single and own std per night and axis with their intervals against the specification and both
verdicts, and the nights without a joint night with the reason (docs/report.md). The exit status
is that of *nightsky-replay --campaign --joint*.

# OPTIONS

*-o*, *--output* _FILE_
	HTML file to write (required). A symbolic link is followed: its target is replaced and the
	link stays. A FIFO, socket, character or block device or directory is refused with exit
	73 before anything is opened or written. _-_ writes the page to standard output (the note
	about what was written then goes to standard error).

*--config* _FILE_
	TOML configuration (*nightsky.toml*(5)); its *[spec]* section sets the specified accuracy
	the figures are judged against.

*--aberration* _annual_|_none_
	Annual aberration correction. Default _annual_.

*--title* _TEXT_
	Page title.

*--campaign*
	One page over the nights of a campaign (see DESCRIPTION). Not with *-*.

*--jobs* _N_
	With *--campaign*: the number of worker threads. Default: one per core.

*--joint*
	One page over several trackers of one mount (see DESCRIPTION): at least two inputs, not
	_-_. Fewer than 2 paired epochs is exit 65. With *--campaign*: the joint campaign page
	(see DESCRIPTION), two or more state directories.

*--night-pages*
	With *--campaign --joint*: also write each joint night's page beside _FILE_, as
	_NAME.night-N.html_ (N from 1), linked from the campaign page. Not with *-o -*.

*--max-skew-s* _S_
	With *--joint*: the largest difference between the trackers' time tags within one paired
	epoch. Default: half the longest poll period.

*--version*
	Print "nightsky-report <version>" and exit.

*-h*, *--help*
	Print the options and exit.

# EXIT STATUS

The same table for every nightsky program (sysexits(3)):

*0*
	The report was written; *--help*, *--version*.

*64* (EX_USAGE)
	Command line usage error: an unknown option, no capture, no *-o*; *--joint* with fewer than
	two inputs, with _-_ or with *--campaign*.

*65* (EX_DATAERR)
	A capture is malformed or cannot be read (the message names the file and line); with
	*--joint*, fewer than 2 paired epochs.

*66* (EX_NOINPUT)
	A capture or the *--config* file does not exist.

*73* (EX_CANTCREAT)
	The *-o* file cannot be written, or names a FIFO, socket, device or directory.

*78* (EX_CONFIG)
	The configuration is invalid (the file, or *--aberration*).

# CAMPAIGN EXIT STATUS

With *--campaign* the page is written with every night that can be analysed, and the status
says whether some could not: *65* when a night's capture is malformed, truncated or corrupt (or its recorded
configuration cannot be read), else *66* when a night's input does not exist (a missing file, a
session directory without *capture* or *capture.zst*), else *74* when one cannot be read, else
*1* when a night's Earth-rate check failed, else *0*. Each failed night is listed with its
reason (the reader's message, naming the file and the line or compressed byte offset), on
the page and on standard error. *64* and *78* keep their meaning (a bad command line, a bad
*--config* or flag: no night is replayed).

# EXAMPLES

	nightsky-report /var/lib/nightsky/ttyUSB0/current/capture -o night.html
	nightsky-report --campaign /var/lib/nightsky/ttyUSB0 -o campaign.html
	nightsky-report --joint /var/lib/nightsky/ttyUSB0/current /var/lib/nightsky/ttyUSB1/current \
	    /var/lib/nightsky/ttyUSB2/current -o joint.html

	nightsky-report night.cap -o - | gzip > night.html.gz

# SEE ALSO

*nightsky-replay*(1), *nightskyd*(8), *nightsky.toml*(5)
