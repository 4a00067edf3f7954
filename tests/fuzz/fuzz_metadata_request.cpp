// dnfkitd's request lines. The parsing of a metadata request
// (MetadataSession::answer and refusal_of) and of the data port's token
// line (DataClient::read_token) are private to daemon/stream_server.cpp
// and reached only through sockets, so this target does what they do, step
// for step, with the same nlohmann::json calls: a 4096-byte line limit,
// json::parse, the shape check, the token, the request name. A session
// reads several lines: the input is split at LF, as async_read_until does.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "fuzz_support.hpp"

namespace {

constexpr std::size_t kMaxRequest = 4096;  // stream_server.cpp's limit on one line
const std::string kToken = "0123456789abcdef";

// refusal_of: why `request` is refused, or nothing; the right token
// authorises the session.
std::optional<std::string> refusal_of(const nlohmann::json& request, bool& authorised) {
  if (!request.is_object() || !request.contains("request") || !request["request"].is_string()) {
    return "expected {\"request\": \"metadata\"} or {\"request\": \"status\"}";
  }
  if (!authorised) {
    if (!request.contains("token") || request["token"] != kToken) return "token required";
    authorised = true;
  }
  const auto what = request["request"].get<std::string>();
  if (what != "metadata" && what != "status") return "unknown request '" + what + "'";
  return std::nullopt;
}

// answer: false when the session would reply with an error and close.
bool answer(const std::string& line, bool& authorised) {
  nlohmann::json request;
  try {
    request = nlohmann::json::parse(line);
  } catch (const std::exception&) {
    return false;
  }
  const auto refusal = refusal_of(request, authorised);
  // reply_and_close dumps the refusal, which may quote the request's name,
  // with nothing to catch an exception inside the server's Asio handler.
  if (refusal) (void)nlohmann::json{{"error", *refusal}}.dump();
  return !refusal;
}

// read_token: the data port's first line must be the token.
bool token_accepted(std::string line) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  return line == kToken;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view input = dnfkit::fuzz::text(dnfkit::fuzz::bytes(data, size));
  const auto first_lf = input.find('\n');
  if (first_lf != std::string_view::npos && first_lf < kMaxRequest) {
    (void)token_accepted(std::string(input.substr(0, first_lf + 1)));
  }
  bool authorised = (size > 0 && data[0] % 2 == 0);  // loopback without a token
  for (std::size_t lf; (lf = input.find('\n')) != std::string_view::npos; input.remove_prefix(lf + 1)) {
    if (lf + 1 > kMaxRequest) break;  // "request line longer than 4096 bytes"
    if (!answer(std::string(input.substr(0, lf + 1)), authorised)) break;
  }
  return 0;
}
