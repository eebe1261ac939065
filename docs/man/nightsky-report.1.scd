nightsky-report(1) "nightsky" "User Commands"

# NAME

nightsky-report - the night's relative-accuracy figures as one HTML page

# SYNOPSIS

*nightsky-report* [_OPTIONS_] *-o* _FILE_ _CAPTURE_...

# DESCRIPTION

*nightsky-report* replays the captures (as *nightsky-replay*(1) does) and writes the morning
report: one self-contained HTML page (inline SVG and CSS, no scripts, no external resources)
with the night's figures against the specification and the plots they are read by. The page is
written next to _FILE_ and renamed, so a reader never sees half of it and a failure leaves the
previous page as it was.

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

*--version*
	Print "nightsky-report <version>" and exit.

*-h*, *--help*
	Print the options and exit.

# EXIT STATUS

The same table for every nightsky program (sysexits(3)):

*0*
	The report was written; *--help*, *--version*.

*64* (EX_USAGE)
	Command line usage error: an unknown option, no capture, no *-o*.

*65* (EX_DATAERR)
	A capture is malformed or cannot be read (the message names the file and line).

*66* (EX_NOINPUT)
	A capture or the *--config* file does not exist.

*73* (EX_CANTCREAT)
	The *-o* file cannot be written, or names a FIFO, socket, device or directory.

*78* (EX_CONFIG)
	The configuration is invalid (the file, or *--aberration*).

# EXAMPLES

	nightsky-report /var/lib/nightsky/ttyUSB0/current/capture -o night.html

	nightsky-report night.cap -o - | gzip > night.html.gz

# SEE ALSO

*nightsky-replay*(1), *nightskyd*(8), *nightsky.toml*(5)
