#include "roomcast/http/request_reader.hpp"

#include <string>

namespace roomcast::http {

namespace bhttp = boost::beast::http;

namespace {

// Every value of header `name`, joined by `separator` ("" when absent).
template <typename Name>
std::string joined(const bhttp::request<bhttp::string_body>& message, Name name,
                   const char* separator) {
  std::string out;
  const auto [first, last] = message.equal_range(name);
  for (auto it = first; it != last; ++it) {
    if (it != first) out += separator;
    out += std::string(it->value());
  }
  return out;
}

}  // namespace

HttpRequest requestFrom(const bhttp::request<bhttp::string_body>& message) {
  HttpRequest request;
  request.method = std::string(message.method_string());
  request.target = std::string(message.target());
  request.authorization = joined(message, bhttp::field::authorization, ",");
  request.requested_with = joined(message, "X-Requested-With", ",");
  request.host = joined(message, bhttp::field::host, ",");
  request.origin = joined(message, bhttp::field::origin, ",");
  request.cookie = joined(message, bhttp::field::cookie, "; ");
  request.upgrade = joined(message, bhttp::field::upgrade, ",");
  request.body = message.body();
  return request;
}

}  // namespace roomcast::http
