# Alert rules for polard (contrib/prometheus/polard.yml loads this file; docs/web.md lists
# the metrics). Thresholds are examples: tune them to the lab's cameras.
groups:
  - name: polard
    rules:
      - alert: PolardDown
        expr: up{job=~"polard.*"} == 0
        for: 1m
        labels:
          severity: critical
        annotations:
          summary: "polard on {{ $labels.instance }} does not answer /metrics"

      # The /healthz rule: healthy exactly while the camera streams.
      - alert: PolardCameraNotStreaming
        expr: polard_camera_state{state="streaming"} == 0
        for: 2m
        labels:
          severity: critical
        annotations:
          summary: "camera {{ $labels.camera_serial }} on {{ $labels.instance }} is not streaming"
          description: "See /healthz or `polarctl status` for the state and the last error."

      - alert: PolardCameraReconnecting
        expr: increase(polard_camera_reconnects_total[15m]) > 3
        labels:
          severity: warning
        annotations:
          summary: "camera {{ $labels.camera_serial }} reconnected {{ $value }} times in 15 minutes"

      # Drops rising: frames lost inside polard (every cause but latest-frame-wins skips,
      # which overload = latest makes on purpose).
      - alert: PolardFramesDropped
        expr: sum by (instance, camera_serial) (rate(polard_frames_dropped_total{cause!="skipped_frames"}[5m])) > 0.1
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "camera {{ $labels.camera_serial }} drops {{ $value | humanize }} frames/s"
          description: "By cause: sum by (cause) (rate(polard_frames_dropped_total[5m]))"

      - alert: PolardFramesSkipped
        expr: >
          rate(polard_frames_dropped_total{cause="skipped_frames"}[10m])
            > 0.5 * rate(polard_frames_received_total[10m])
        for: 10m
        labels:
          severity: info
        annotations:
          summary: "camera {{ $labels.camera_serial }}: the demosaicer skips more than half the frames"

      - alert: PolardLatencyHigh
        expr: >
          histogram_quantile(0.99, sum by (instance, camera_serial, le)
            (rate(polard_frame_latency_seconds_bucket[5m]))) > 1
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "camera {{ $labels.camera_serial }}: p99 latency {{ $value | humanizeDuration }}"

      - alert: PolardCameraWorkerCrashes
        expr: increase(polard_worker_crashes_total[1h]) > 0
        labels:
          severity: warning
        annotations:
          summary: "the camera worker of {{ $labels.camera_serial }} crashed {{ $value }} times in an hour"

      - alert: PolardCameraHot
        expr: polard_camera_temperature_celsius > 65
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "camera {{ $labels.camera_serial }} at {{ $value }} °C"
