# Prometheus scrape config for polard's /metrics (docs/web.md). Merge into prometheus.yml
# (or use as it is: `prometheus --config.file=contrib/prometheus/polard.yml`).
# Every sample carries camera_serial, so one job serves a fleet of cameras; `instance`
# tells the camera PCs apart.
global:
  scrape_interval: 15s
  evaluation_interval: 15s

rule_files:
  - polard-alerts.yml

scrape_configs:
  - job_name: polard
    metrics_path: /metrics
    scrape_interval: 5s       # fps and queue depth are recent averages; 5 s shows them moving
    scrape_timeout: 4s
    static_configs:
      - targets:
          - 127.0.0.1:8080    # [http] endpoint of each polard (config/polard.conf.example)
        labels:
          site: lab

  # A polard on another machine serves [http] only with TLS and a token (docs/web.md,
  # "Access"): Prometheus sends the token as a Bearer header.
  - job_name: polard-remote
    metrics_path: /metrics
    scheme: https
    authorization:
      type: Bearer
      credentials_file: /etc/prometheus/polard.token   # the line of polard's [http] token_file
    tls_config:
      ca_file: /etc/prometheus/polard-ca.pem           # or the self-signed tls_certificate itself
    static_configs:
      - targets:
          - camera-pc-1:8443
