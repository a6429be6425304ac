#pragma once
// A StatusReply with every field /metrics reads set to a distinct value (metrics and health
// tests): the numbers name where they come from, so a sample that reads the wrong field
// shows up as a wrong value.
#include <cstdint>

#include "polar/v1/control.pb.h"

namespace polar::web::test {

inline v1::StatusReply full_status() {
  v1::StatusReply s;
  s.set_state(v1::CAMERA_STATE_STREAMING);
  s.set_state_since_ns(1'797'000'000'000'000'000ull); // 2026-12-11T14:40:00Z
  s.set_reconnects(4);
  s.set_uptime_s(123.5);
  s.set_daemon_version("0.9.1");
  auto *c = s.mutable_camera();
  c->set_serial("SER123");
  c->set_vendor("PolarVendor");
  c->set_model("IMX250MZR \"fake\" \\ cam\nline2"); // a quote, a backslash and a line feed to escape
  c->set_firmware_version("1.2");
  c->set_device_id("PolarVendor-SER123");
  c->set_address("127.0.0.1");
  s.set_camera_temperature_c(41.25);
  auto *trigger = s.mutable_trigger();
  trigger->set_mode("software");
  trigger->set_source("Software");
  trigger->set_waiting(true);
  trigger->set_triggers_sent(12);
  trigger->set_triggers_answered(11);
  trigger->set_triggers_missed(1);
  auto *clock = s.mutable_device_clock();
  clock->set_source(v1::DeviceTime::SOURCE_ARRIVAL_FIT);
  clock->set_host_ns(1'797'000'000'000'000'000ull);
  clock->set_uncertainty_ns(12'500);
  clock->set_drift_ppm(-37.5);
  clock->set_resets(2);
  clock->set_frames(600);
  s.set_fps_in(24.5);
  s.set_fps_out(23.75);
  s.set_frames_received(1001);
  s.set_frames_published(990);
  auto *d = s.mutable_drops();
  d->set_incomplete_buffers(1);
  d->set_buffer_timeouts(2);
  d->set_buffer_underruns(3);
  d->set_buffer_errors(4);
  d->set_frame_id_gaps(5);
  d->set_queue_full(6);
  d->set_processing_errors(7);
  d->set_publish_errors(8);
  d->set_rejected_frames(9);
  d->set_skipped_frames(10);
  auto fill = [](v1::LatencyStats &l, std::uint64_t base) {
    l.set_p50_ns(base);
    l.set_p90_ns(2 * base);
    l.set_p99_ns(3 * base);
    l.set_max_ns(4 * base);
    l.set_samples(256);
    const double bounds[] = {1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000};
    std::uint64_t n = 0;
    for (double b : bounds) {
      l.add_bucket_upper_ms(b);
      l.add_bucket_counts(n += base / 1'000'000);
    }
    l.set_count(n + 7);
    l.set_sum_ns(base * 1000);
  };
  fill(*s.mutable_latency(), 30'000'000);
  fill(*s.mutable_processing(), 20'000'000);
  s.set_queue_depth(2);
  s.set_queue_capacity(8);
  auto *dm = s.mutable_demosaic();
  dm->set_method("pfadn");
  dm->set_model_name("pfadn-default");
  dm->set_model_version("1");
  dm->set_model_sha256("abc123");
  dm->set_kernel_tier("avx2");
  dm->set_threads(2);
  dm->set_precision("fp32");
  s.set_overload("latest");
  s.set_worker_crashes(11);
  s.set_worker_restarts(12);
  auto *ctl = s.mutable_control();
  ctl->set_requests(101);
  ctl->set_errors(102);
  ctl->set_busy(103);
  ctl->set_timeouts(104);
  ctl->set_replies_refused(105);
  ctl->set_requests_discarded(106);
  ctl->set_clients_cut_off(107);
  ctl->set_replies_undeliverable(108);
  ctl->set_reply_bytes_held(109);
  ctl->set_peak_reply_bytes_held(110);
  ctl->set_clients_holding(111);
  ctl->set_reply_bytes_limit(112);
  ctl->set_client_reply_bytes_limit(113);
  ctl->set_memory_trims(114);
  ctl->set_snapshots_waited(115);
  ctl->set_snapshots(116);
  auto *sec = s.mutable_security();
  sec->set_mechanism("curve");
  sec->set_insecure_remote(false);
  sec->set_authorized_keys(3);
  sec->set_subscribe_denied(201);
  sec->set_control_denied(202);
  sec->set_requests_denied(203);
  sec->set_handshakes_failed(204);
  sec->add_subscribers()->set_key_name("alice");
  sec->add_subscribers()->set_key_name("bob");
  auto *r = s.mutable_recording();
  r->set_active(true);
  r->set_file("/var/lib/polard/run1.h5");
  r->set_frames_written(301);
  r->set_frames_lost(302);
  r->set_queue_depth(3);
  r->set_queue_capacity(64);
  r->set_bytes_written(303);
  r->set_write_ms_p50(4.5);
  r->set_seconds(60);
  auto *h = s.mutable_http();
  h->set_endpoint("http://127.0.0.1:8080");
  h->set_tls(false);
  h->set_token_required(true);
  h->set_viewers(2);
  h->set_max_viewers(32);
  h->set_view_fps(10);
  h->set_viewers_total(401);
  h->set_viewers_refused(402);
  h->set_viewers_dropped_slow(403);
  h->set_requests(404);
  h->set_requests_denied(405);
  h->set_requests_rejected(406);
  h->set_pictures_encoded(407);
  h->set_pictures_sent(408);
  h->set_pictures_skipped(409);
  h->set_bytes_sent(410);
  h->set_snapshots(411);
  return s;
}

} // namespace polar::web::test
