nightsky-probe(1) "nightsky" "User Commands"

# NAME

nightsky-probe - first contact with a star tracker: how nightsky must read it, decided by the sky

# SYNOPSIS

*nightsky-probe* [*--device* _DEV_] [*--duration* _S_] [*--config* _FILE_] [*--set* _KEY=VALUE_]... [_OPTIONS_]

# DESCRIPTION

The ST-16RT2's interface document is not public, and the public sources disagree on how to read
it (docs/protocol.md). *nightsky-probe* opens the port (with the same lock as *nightskyd*(8): stop
the daemon first), sends INIT, waits *protocol.init_to_ping_delay_ms*, sends PING (the
identification string), finds the GO flags the tracker ACKs (the configured *protocol.go_flags*,
then 0x0B on a NACK), and polls COMBINATION for *--duration* seconds of real sky, one request in
flight. Every byte goes to a capture (*--capture*), with the configuration it was sent under, so
that the probe's run replays with *nightsky-replay*(1) and can be sent with a report.

It then decodes the capture again under each candidate reading, with the same decoder and
estimator as the daemon, and prints the evidence for each:

- *result image base*: of the candidates (the configured one, 0, -2, +2), the one under which the
  replies decode to unit quaternions (| |q| - 1 | < 1e-9) with sequence numbers that count up;
- *quaternion order and direction*: of the four conventions, the one under which the fixed
  sensor's boresight moves at the Earth's rotation rate, within the larger of
  *estimator.earth_rate_tolerance* and 5 times the slope's own standard error (at 15"/s, a few
  minutes tell the candidates apart by orders of magnitude);
- *GO flags*: those the tracker ACKed;
- *link health*: CRC errors, NACKs, timeouts, bad frames; the reply latency (request written to
  reply complete) min / median / p99, and a suggested poll interval (twice the p99 latency, at
  least 20 ms) and reply timeout;
- *temperatures*: the raw ranges with what nightsky's (0.1 deg C per count) and the COSMOS
  driver's formulas make of them. The sky cannot decide these; the probe says so and keeps the
  configured reading.

It ends with a TOML fragment for _/etc/nightsky/nightsky.toml_ (_[tracker]_, _[protocol]_,
_[acquisition]_); a line it could not decide is commented out with "NOT DECIDED".

Put the tracker on its roof mount first (boresight near the zenith, at night): the Earth-rate
evidence needs a fixed sensor and real stars.

# OPTIONS

*--device* _DEV_
	Serial device (default *acquisition.device*).

*--duration* _S_
	Seconds of polling after the start-up. Default 300 (5 min).

*--poll-interval* _S_, *--reply-timeout* _S_
	Request period and reply timeout, seconds. Default *acquisition.poll_interval_s* and
	*acquisition.reply_timeout_s*.

*--capture* _FILE_
	The capture of every byte. Default _nightsky-probe-<UTC time>.cap_ in the current directory.

*--config* _FILE_, *--set* _SECTION.KEY=VALUE_
	The configuration (*nightsky.toml*(5)): its reading is tried first, and its addresses,
	baud rate and selection are used.

*--version*
	Print "nightsky-probe <version>" and exit.

# EXIT STATUS

*0*
	Every decidable reading was decided (image base, quaternion order and direction, GO flags).

*65* (EX_DATAERR)
	The data contradict every candidate of an item (no image base decodes the replies, no
	convention follows the Earth's rotation, every GO byte was NACKed): send the capture.

*69* (EX_UNAVAILABLE)
	No tracker answering: no reply to INIT, PING or COMBINATION.

*75* (EX_TEMPFAIL)
	Not everything could be decided (too little data, or several candidates fit): run again
	with a longer *--duration*.

*64*, *66*, *73*, *74*, *78*
	As for every nightsky program (docs/exit-codes.md): command line, missing device, the
	capture cannot be written, the port cannot be opened (busy: another nightskyd holds the
	lock), configuration.

# EXAMPLES

	sudo systemctl stop nightsky@ttyUSB0
	nightsky-probe --device /dev/ttyUSB0
	nightsky-probe --device /dev/ttyUSB0 --duration 60 --set protocol.go_flags=0x0B

# SEE ALSO

*nightskyd*(8), *nightsky-replay*(1), *nightsky-sim*(1), *nightsky.toml*(5)
