// ControlLostWatch against a stand-in for an Aravis GigE device: a GObject with a
// "control-lost" signal (no class handler, as ArvDevice's) emitted from a thread of its
// own, which its finalize joins, as arv_gv_device_finalize() joins the heartbeat thread.
// An emission holds a reference to the device while handlers run; a device whose last
// other reference goes meanwhile must still be finalised by the watch's owner, not by
// the emitting thread (which would join itself: "Resource deadlock avoided", abort).
#include <gtest/gtest.h>

#include <glib-object.h>

#include <atomic>
#include <chrono>
#include <future>
#include <optional>
#include <thread>

#include "camera/aravis_camera.h"

namespace {

using namespace std::chrono_literals;

struct TestDevice {
  GObject parent;
  GThread *emitter;
  GMutex mutex;
  GCond cond;
  gboolean go;
};
struct TestDeviceClass {
  GObjectClass parent_class;
};

guint control_lost_signal = 0;
GObjectClass *parent_class = nullptr;
std::atomic<std::thread::id> finalised_on{};
std::atomic<int> finalised{0};
std::atomic<bool> stall_returned{false};

GType test_device_get_type();

void test_device_finalize(GObject *object) {
  auto *d = reinterpret_cast<TestDevice *>(object);
  finalised_on = std::this_thread::get_id();
  ++finalised;
  if (d->emitter) // aborts ("Resource deadlock avoided") when run by the emitter itself
    g_thread_join(d->emitter);
  g_mutex_clear(&d->mutex);
  g_cond_clear(&d->cond);
  parent_class->finalize(object);
}

void test_device_class_init(gpointer klass, gpointer) {
  parent_class = G_OBJECT_CLASS(g_type_class_peek_parent(klass));
  G_OBJECT_CLASS(klass)->finalize = test_device_finalize;
  control_lost_signal = g_signal_new("control-lost", G_TYPE_FROM_CLASS(klass), G_SIGNAL_RUN_LAST, 0, nullptr,
                                     nullptr, g_cclosure_marshal_VOID__VOID, G_TYPE_NONE, 0);
}

void test_device_init(GTypeInstance *instance, gpointer) {
  auto *d = reinterpret_cast<TestDevice *>(instance);
  d->emitter = nullptr;
  d->go = FALSE;
  g_mutex_init(&d->mutex);
  g_cond_init(&d->cond);
}

GType test_device_get_type() {
  static const GType type = g_type_register_static_simple(
      G_TYPE_OBJECT, "PolarControlLostTestDevice", sizeof(TestDeviceClass), test_device_class_init,
      sizeof(TestDevice), test_device_init, GTypeFlags(0));
  return type;
}

// The emitter thread, like Aravis' heartbeat: emits control-lost once when told to. It
// holds no reference of its own (Aravis' heartbeat thread holds none either).
gpointer emit_when_told(gpointer data) {
  auto *d = static_cast<TestDevice *>(data);
  g_mutex_lock(&d->mutex);
  while (!d->go)
    g_cond_wait(&d->cond, &d->mutex);
  g_mutex_unlock(&d->mutex);
  g_signal_emit(d, control_lost_signal, 0);
  return nullptr;
}

// A new device (one reference: the caller's, standing for ArvCamera's) with its emitter.
TestDevice *new_device() {
  auto *d = static_cast<TestDevice *>(g_object_new(test_device_get_type(), nullptr));
  d->emitter = g_thread_new("test-heartbeat", emit_when_told, d);
  return d;
}

void tell_to_emit(TestDevice *d) {
  g_mutex_lock(&d->mutex);
  d->go = TRUE;
  g_cond_signal(&d->cond);
  g_mutex_unlock(&d->mutex);
}

// A handler that keeps the emission (and so its reference to the device) going for a
// while, as a preempted heartbeat thread would, after telling the test it runs.
struct Stall {
  std::promise<void> entered;
  std::chrono::milliseconds how_long;
};
void stall(GObject *, gpointer data) {
  auto *s = static_cast<Stall *>(data);
  s->entered.set_value();
  std::this_thread::sleep_for(s->how_long);
  stall_returned = true;
}

class ControlLostWatchTest : public ::testing::Test {
protected:
  void SetUp() override {
    finalised = 0;
    stall_returned = false;
  }
};

TEST_F(ControlLostWatchTest, ReleasingWhileAnEmissionHoldsTheDeviceFinalisesItOnTheOwnersThread) {
  TestDevice *d = new_device();
  auto watch = std::make_unique<polar::camera::ControlLostWatch>(G_OBJECT(d));
  Stall s{{}, 300ms};
  g_signal_connect(d, "control-lost", G_CALLBACK(stall), &s); // runs after the watch's handler
  tell_to_emit(d);
  s.entered.get_future().wait(); // the emission is under way and holds the device
  EXPECT_TRUE(watch->fired());

  // The owner lets go, as the teardown thread does after control-lost.
  watch->disconnect();
  g_object_unref(d);
  EXPECT_EQ(finalised, 0) << "the emission still holds the device";
  watch.reset(); // waits for the emission to drop its reference, then finalises here
  EXPECT_TRUE(stall_returned) << "released before the emission ended";
  EXPECT_EQ(finalised, 1);
  EXPECT_EQ(finalised_on.load(), std::this_thread::get_id());
}

// GLib keeps the first handler of the list referenced for a whole emission, so above the
// watch's handler is released only as the emission ends; here it is released at once, and
// only the toggle reference tells when the emission lets go of the device.
TEST_F(ControlLostWatchTest, AnEmissionThatHasNotReachedTheHandlerStillKeepsTheDeviceUntilItEnds) {
  TestDevice *d = new_device();
  Stall s{{}, 300ms};
  g_signal_connect(d, "control-lost", G_CALLBACK(stall), &s); // runs before the watch's handler
  auto watch = std::make_unique<polar::camera::ControlLostWatch>(G_OBJECT(d));
  tell_to_emit(d);
  s.entered.get_future().wait();
  watch->disconnect(); // at once: the emission has not reached the watch's handler
  EXPECT_FALSE(watch->fired());
  g_object_unref(d);
  EXPECT_EQ(finalised, 0) << "the emission still holds the device";
  watch.reset();
  EXPECT_TRUE(stall_returned) << "released before the emission ended";
  EXPECT_EQ(finalised, 1);
  EXPECT_EQ(finalised_on.load(), std::this_thread::get_id());
}

TEST_F(ControlLostWatchTest, WaitsForAnotherOwnerAndFinalisesOnItsOwnThread) {
  TestDevice *d = new_device();
  g_object_ref(d); // a second owner, released on another thread a little later
  std::optional<polar::camera::ControlLostWatch> watch;
  watch.emplace(G_OBJECT(d));
  std::atomic<bool> emitted{false};
  g_signal_connect(d, "control-lost", G_CALLBACK(+[](GObject *, gpointer flag) {
                     static_cast<std::atomic<bool> *>(flag)->store(true);
                   }),
                   &emitted);
  tell_to_emit(d);
  for (int i = 0; i < 500 && !emitted; ++i)
    std::this_thread::sleep_for(2ms);
  ASSERT_TRUE(emitted);
  EXPECT_TRUE(watch->fired());
  g_object_unref(d);
  std::thread other([d] {
    std::this_thread::sleep_for(200ms);
    g_object_unref(d);
  });
  watch.reset();
  EXPECT_EQ(finalised, 1);
  EXPECT_EQ(finalised_on.load(), std::this_thread::get_id());
  other.join();
}

TEST_F(ControlLostWatchTest, AnEmissionAfterDisconnectReachesNoHandler) {
  TestDevice *d = new_device();
  std::optional<polar::camera::ControlLostWatch> watch;
  watch.emplace(G_OBJECT(d));
  watch->disconnect();
  g_object_unref(d); // the device lives on in the watch
  tell_to_emit(d);
  std::this_thread::sleep_for(50ms);
  EXPECT_FALSE(watch->fired());
  watch.reset();
  EXPECT_EQ(finalised, 1);
  EXPECT_EQ(finalised_on.load(), std::this_thread::get_id());
}

// What the watch prevents, shown with the same device: a plain reference released while
// the emission holds the device leaves the emission's unref the last, on the emitting
// thread, whose finalize joins that thread itself.
void release_during_an_emission_without_a_watch() {
  TestDevice *d = new_device();
  Stall s{{}, 300ms};
  g_signal_connect(d, "control-lost", G_CALLBACK(stall), &s);
  tell_to_emit(d);
  s.entered.get_future().wait();
  g_object_unref(d);
  std::this_thread::sleep_for(2s);
}

TEST_F(ControlLostWatchTest, WithoutTheWatchTheEmittingThreadFinalisesTheDeviceAndGLibAborts) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(release_during_an_emission_without_a_watch(), "Resource deadlock avoided");
}

} // namespace
