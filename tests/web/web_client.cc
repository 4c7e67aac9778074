#include "tests/web/web_client.h"

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cctype>

namespace kinema::web::testing {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

bool SameName(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

std::string HostOf(int port, const Headers& headers) {
  for (const auto& [name, value] : headers) {
    if (SameName(name, "Host")) return value;
  }
  return "127.0.0.1:" + std::to_string(port);
}

tcp::endpoint Loopback(int port) {
  return {net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)};
}

// Runs `ioc` until its work is done (every operation here has a deadline on its stream).
void RunAll(net::io_context& ioc) {
  ioc.restart();
  ioc.run();
}

}  // namespace

std::string HttpResponse::Header(const std::string& name) const {
  for (const auto& [n, value] : headers) {
    if (SameName(n, name)) return value;
  }
  return "";
}

HttpResponse Http(int port, const std::string& method, const std::string& target,
                  const Headers& headers, std::chrono::milliseconds timeout) {
  HttpResponse out;
  net::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(timeout);
  beast::error_code ec;
  stream.async_connect(Loopback(port), [&](beast::error_code e) { ec = e; });
  RunAll(ioc);
  if (ec) {
    out.error = "connect: " + ec.message();
    return out;
  }
  http::request<http::string_body> req;
  req.version(11);
  const http::verb verb = http::string_to_verb(method);
  if (verb == http::verb::unknown) {
    req.method_string(method);
  } else {
    req.method(verb);
  }
  req.target(target);
  req.set(http::field::host, HostOf(port, headers));
  for (const auto& [name, value] : headers) {
    if (!SameName(name, "Host")) req.set(name, value);
  }
  if (verb == http::verb::post || verb == http::verb::put) req.body() = "x=1";
  req.prepare_payload();
  req.keep_alive(false);
  http::async_write(stream, req, [&](beast::error_code e, size_t) { ec = e; });
  RunAll(ioc);
  if (ec) {
    out.error = "write: " + ec.message();
    return out;
  }
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(64u << 20);
  if (verb == http::verb::head) parser.skip(true);
  http::async_read(stream, buffer, parser, [&](beast::error_code e, size_t) { ec = e; });
  RunAll(ioc);
  if (ec) {
    out.error = "read: " + ec.message();
    return out;
  }
  const http::response<http::string_body>& res = parser.get();
  out.status = res.result_int();
  for (const auto& field : res) {
    out.headers.emplace_back(std::string(field.name_string()), std::string(field.value()));
  }
  out.body = res.body();
  return out;
}

struct WsClient::Impl {
  net::io_context ioc;
  websocket::stream<beast::tcp_stream> ws{ioc};
  beast::flat_buffer buffer;
  bool ok = false, closed = false;
  int status = 0;
  std::string error;

  // Marks the connection ended by `ec`: by the other end (a close, EOF, a reset...) unless it is
  // our own deadline.
  void Ended(beast::error_code ec, const std::string& what) {
    ok = false;
    closed = closed || ec != beast::error::timeout;
    error = what + ": " + ec.message();
    beast::error_code ignored;
    beast::get_lowest_layer(ws).socket().close(ignored);
  }

  bool Write(const std::string& data, bool binary) {
    if (!ok) return false;
    ws.binary(binary);
    beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(5));
    beast::error_code ec;
    ws.async_write(net::buffer(data), [&](beast::error_code e, size_t) { ec = e; });
    RunAll(ioc);
    if (ec) {
      Ended(ec, "write");
      return false;
    }
    beast::get_lowest_layer(ws).expires_never();
    return true;
  }
};

WsClient::WsClient(int port, WsOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  beast::tcp_stream& stream = beast::get_lowest_layer(s.ws);
  beast::error_code ec;
  if (options.receive_buffer_bytes > 0) {
    stream.socket().open(tcp::v4(), ec);
    if (!ec) {
      stream.socket().set_option(
          net::socket_base::receive_buffer_size(options.receive_buffer_bytes), ec);
    }
    if (ec) {
      s.error = "socket: " + ec.message();
      return;
    }
  }
  stream.expires_after(options.timeout);
  stream.async_connect(Loopback(port), [&](beast::error_code e) { ec = e; });
  RunAll(s.ioc);
  if (ec) {
    s.error = "connect: " + ec.message();
    return;
  }
  const Headers extra = options.headers;
  s.ws.set_option(websocket::stream_base::decorator([extra](websocket::request_type& req) {
    for (const auto& [name, value] : extra) {
      if (!SameName(name, "Host")) req.set(name, value);
    }
  }));
  s.ws.read_message_max(64u << 20);
  websocket::response_type res;
  s.ws.async_handshake(res, HostOf(port, options.headers), options.target,
                       [&](beast::error_code e) { ec = e; });
  RunAll(s.ioc);
  s.status = res.result_int();
  if (ec) {
    s.error = "handshake: " + ec.message();
    beast::error_code ignored;
    stream.socket().close(ignored);
    return;
  }
  stream.expires_never();
  s.ok = true;
}

WsClient::~WsClient() {
  beast::error_code ignored;
  beast::get_lowest_layer(impl_->ws).socket().close(ignored);
}

bool WsClient::ok() const { return impl_->ok; }
int WsClient::status() const { return impl_->status; }
const std::string& WsClient::error() const { return impl_->error; }
bool WsClient::closed() const { return impl_->closed; }

std::optional<WsMessage> WsClient::Read(std::chrono::milliseconds timeout) {
  Impl& s = *impl_;
  if (!s.ok) return std::nullopt;
  beast::get_lowest_layer(s.ws).expires_after(timeout);
  beast::error_code ec;
  s.buffer.clear();
  s.ws.async_read(s.buffer, [&](beast::error_code e, size_t) { ec = e; });
  RunAll(s.ioc);
  if (ec) {
    s.Ended(ec, ec == beast::error::timeout ? "read (nothing came in time)" : "read");
    return std::nullopt;
  }
  beast::get_lowest_layer(s.ws).expires_never();
  WsMessage m;
  m.binary = s.ws.got_binary();
  m.data = beast::buffers_to_string(s.buffer.data());
  return m;
}

bool WsClient::SendText(const std::string& text) { return impl_->Write(text, false); }
bool WsClient::SendBinary(const std::string& bytes) { return impl_->Write(bytes, true); }

void WsClient::Close(std::chrono::milliseconds timeout) {
  Impl& s = *impl_;
  if (!s.ok) return;
  beast::get_lowest_layer(s.ws).expires_after(timeout);
  s.ws.async_close(websocket::close_code::normal, [](beast::error_code) {});
  RunAll(s.ioc);
  s.ok = false;
  beast::error_code ignored;
  beast::get_lowest_layer(s.ws).socket().close(ignored);
}

}  // namespace kinema::web::testing
