#pragma once
// requestFrom: the fields of a request parsed by Beast that the RequestHandler reads (method,
// target, the headers of the access checks, the body), so the session and the fuzz target
// (tests/fuzz/fuzz_http_request.cpp) hand the handler the same thing. The peer and local
// addresses are the caller's to fill in. A header that must be single (Host, Origin) but
// comes twice is joined with ',' and so never matches an allowed name. Pure; any thread.

#include <utility>  // before Asio: Boost 1.74 with C++20 needs std::exchange

#include <boost/beast/http.hpp>

#include "roomcast/http/request_handler.hpp"

namespace roomcast::http {

HttpRequest requestFrom(
    const boost::beast::http::request<boost::beast::http::string_body>& message);

}  // namespace roomcast::http
