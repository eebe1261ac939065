# Alerting rules for nightskyd's Prometheus textfile (docs/monitoring.md), read through
# node-exporter's textfile collector. Installed as /usr/share/nightsky/prometheus/nightsky.rules.yml:
# copy it beside prometheus.yml (Debian: /etc/prometheus/) and list it under `rule_files:`.
# Checked with `promtool check rules` (tests/package/monitoring_test.sh).
groups:
  - name: nightsky
    rules:
      - alert: NightskyTextfileStale
        expr: time() - node_textfile_mtime_seconds{file=~".*nightsky.*\\.prom"} > 120
        for: 2m
        labels:
          severity: warning
        annotations:
          summary: "nightskyd stopped updating its textfile (stopped, or the disk is full)"
      - alert: NightskyNoAcceptedSamples
        expr: time() - nightsky_last_sample_timestamp_seconds > 60
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "no accepted sample for a minute: tracker silent, clock rejections, clouds?"
      - alert: NightskyDeviceDisconnected
        expr: nightsky_device_connected == 0
        for: 2m
        labels:
          severity: critical
        annotations:
          summary: "the tracker's serial device is gone (USB adapter unplugged?)"
      - alert: NightskyDeviceFlapping
        expr: increase(nightsky_link_reconnects_total[1h]) > 3
        labels:
          severity: warning
        annotations:
          summary: "the serial device was reopened {{ $value | humanize }} times in an hour (cable, hub, power?)"
      - alert: NightskyClockUnsynchronised
        expr: nightsky_clock_synchronised == 0
        for: 10m
        labels:
          severity: critical
        annotations:
          summary: "system clock not synchronised: every sample is rejected as clock (docs/clock.md)"
      - alert: NightskyClockErrorLarge
        expr: nightsky_clock_estimated_error_seconds > 0.001
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "the kernel estimates the clock error at {{ $value | humanize }}s (more than 1 ms; docs/clock.md)"
      - alert: NightskyRejectionsHigh
        expr: >
          sum by (instance) (rate(nightsky_samples_total{result!="accepted"}[15m]))
            / sum by (instance) (rate(nightsky_samples_total[15m])) > 0.2
        for: 15m
        labels:
          severity: warning
        annotations:
          summary: "more than 20 % of samples rejected (see nightsky_samples_total by result)"
      - alert: NightskyCaptureLosingRecords
        expr: increase(nightsky_capture_dropped_records_total[10m]) > 0
        labels:
          severity: critical
        annotations:
          summary: "capture records dropped (disk full or too slow): the capture no longer holds the whole night"
      - alert: NightskyCaptureWriteErrors
        expr: increase(nightsky_capture_write_errors_total[10m]) > 0
        labels:
          severity: warning
        annotations:
          summary: "writes of the capture fail (the records wait in memory; see journalctl -u 'nightsky@*')"
      - alert: NightskyVerdictFail
        expr: nightsky_verdict == -1
        labels:
          severity: info
        annotations:
          summary: "axis {{ $labels.axis }} fails its specification at 95 % confidence"
