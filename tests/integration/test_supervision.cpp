// The thread supervision's arithmetic (daemon/respgated/supervision.hpp), on plain heartbeats.
#include <catch2/catch.hpp>

#include "daemon/respgated/supervision.hpp"

using namespace respgate;

TEST_CASE("supervision: a thread is late once its newest beat is older than its timeout") {
  SharedState state;
  ThreadSupervisor s;
  state.acquisition.beat(1'000);
  state.publisher.beat(1'000);
  s.watch(WatchedThread::kAcquisition, state.acquisition, 500);
  s.watch(WatchedThread::kPublisher, state.publisher, 2'000);
  CHECK(s.late(1'500) == 0);  // exactly at the timeout: not yet
  CHECK(s.late(1'501) == late_bit(WatchedThread::kAcquisition));
  CHECK(s.late(3'001) == (late_bit(WatchedThread::kAcquisition) | late_bit(WatchedThread::kPublisher)));
  CHECK(s.late(3'001, late_bit(WatchedThread::kPublisher)) == late_bit(WatchedThread::kAcquisition));
  state.acquisition.beat(3'000);
  CHECK(s.late(3'001) == late_bit(WatchedThread::kPublisher));
  // A thread not watched (the recorder when not recording) is never late.
  CHECK_FALSE(s.watched(WatchedThread::kRecorder));
  CHECK((s.late(1'000'000'000) & late_bit(WatchedThread::kRecorder)) == 0);
  CHECK(ThreadSupervisor::describe(s.late(3'600)) == "acquisition, publisher");
  CHECK(ThreadSupervisor::describe(0) == "none");
}

TEST_CASE("supervision: the real-time threads' timeouts follow the frame rate, never below 500 ms") {
  const WatchTimeouts at20 = watch_timeouts(50'000'000);
  CHECK(at20.acquisition_ns == 500'000'000);
  CHECK(at20.processing_ns == 500'000'000);
  const WatchTimeouts at5 = watch_timeouts(200'000'000);  // 5 Hz: 10 periods
  CHECK(at5.acquisition_ns == 2'000'000'000);
  CHECK(at5.processing_ns == 2'000'000'000);
  CHECK(at5.publisher_ns == 1'000'000'000);
  CHECK(at5.commands_ns == 3'000'000'000);
  CHECK(at5.recorder_ns == 10'000'000'000);
  CHECK(at5.couch_check_ns == 5'000'000'000);
}
