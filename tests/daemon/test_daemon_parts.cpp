// The daemon's parts that need no socket: the waiting room of a port that
// takes a token (Admission) and the request parsers (requests.hpp).

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "admission.hpp"
#include "requests.hpp"

using namespace dnfkit::daemon;

TEST(Admission, FullRoomClosesTheOldestForANewcomer) {
  Admission room(1.0, 2);
  std::vector<int> closed;
  const auto a = room.enter([&] { closed.push_back(1); });
  room.enter([&] { closed.push_back(2); });
  EXPECT_EQ(room.waiting(), 2u);
  room.enter([&] { closed.push_back(3); });
  EXPECT_EQ(closed, std::vector<int>{1});
  EXPECT_EQ(room.waiting(), 2u);
  room.leave(a);  // already gone: nothing happens
  EXPECT_EQ(room.waiting(), 2u);
  EXPECT_EQ(room.counters()["evicted"], 1);
}

TEST(Admission, EvictingClosesTheOldestWaiting) {
  Admission room(1.0, 4);
  std::vector<int> closed;
  room.evict_oldest();  // nobody waits: nothing happens
  room.enter([&] { closed.push_back(1); });
  room.enter([&] { closed.push_back(2); });
  room.evict_oldest();
  EXPECT_EQ(closed, std::vector<int>{1});
  EXPECT_EQ(room.waiting(), 1u);
  EXPECT_EQ(room.counters()["evicted"], 1);
}

TEST(Admission, LeavingFreesThePlace) {
  Admission room(1.0, 1);
  bool first_closed = false;
  const auto first = room.enter([&] { first_closed = true; });
  room.leave(first);
  room.count_admission();
  room.enter([] {});
  EXPECT_FALSE(first_closed);
  EXPECT_EQ(room.counters()["admitted"], 1);
  EXPECT_EQ(room.counters()["evicted"], 0);
  EXPECT_THROW(Admission(0.0, 1), std::invalid_argument);
}

TEST(Requests, TokenComparison) {
  EXPECT_TRUE(same_token("0123456789abcdef", "0123456789abcdef"));
  EXPECT_FALSE(same_token("0123456789abcdeF", "0123456789abcdef"));
  EXPECT_FALSE(same_token("0123456789abcde", "0123456789abcdef"));
  EXPECT_FALSE(same_token("0123456789abcdefX", "0123456789abcdef"));
  EXPECT_FALSE(same_token("", ""));  // no token configured matches nothing
  EXPECT_TRUE(is_token_line("secret-secret-16\r\n", "secret-secret-16"));
  EXPECT_FALSE(is_token_line("secret-secret-16 \n", "secret-secret-16"));
}

TEST(Requests, MetadataLines) {
  const std::string token = "0123456789abcdef";
  EXPECT_FALSE(metadata_request("{\"request\": \"status\"}\n", true, token).refusal);
  EXPECT_EQ(metadata_request("{\"request\": \"status\"}\n", false, token).refusal, "token required");
  const auto ok = metadata_request("{\"request\": \"metadata\", \"token\": \"0123456789abcdef\"}\n", false, token);
  EXPECT_FALSE(ok.refusal);
  EXPECT_TRUE(ok.authorised_now);
  EXPECT_EQ(metadata_request("{\"request\": \"status\", \"token\": 7}\n", false, token).refusal, "token required");
  EXPECT_EQ(metadata_request("hello\n", true, token).refusal, "not a JSON object");
  EXPECT_EQ(metadata_request("{\"request\": \"shutdown\"}\n", true, token).refusal, "unknown request \"shutdown\"");
  EXPECT_EQ(metadata_request("[1]\n", true, token).refusal, "expected {\"request\": \"metadata\"} or {\"request\": \"status\"}");
}
