#include "web/web_server.h"

#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <sstream>
#include <thread>

#include "msgs/transport.h"
#include "web/page_messages.h"

namespace kinema::web {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

constexpr size_t kMaxHeaderBytes = 8192;
constexpr size_t kMaxRequestBodyBytes = 65536;
constexpr size_t kMaxPageMessageBytes = 65536;  // a page's WebSocket message
constexpr auto kRequestTimeout = std::chrono::seconds(30);
// The kernel's send buffer of a page's socket: small while poses go out, so that what a slow
// page cannot take backs up into its outbox (where newer poses replace older ones) rather than
// into seconds of stale frames in the kernel; large while a bulk message (the scene's meshes)
// goes out, which a small buffer would slow to a crawl.
constexpr int kPoseSendBufferBytes = 16384;
constexpr int kBulkSendBufferBytes = 4 << 20;
constexpr size_t kBulkMessageBytes = 65536;
constexpr char kCookie[] = "kinema_token";
constexpr char kServerName[] = "kinema_web";

std::string_view View(beast::string_view s) { return {s.data(), s.size()}; }

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Compares in time independent of where the strings differ.
bool SameToken(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return diff == 0;
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// Percent-decoding ('+' is a space in a query, itself in a path); nullopt for a malformed
// escape or a NUL.
std::optional<std::string> Unescape(std::string_view s, bool plus_is_space) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = HexValue(s[i + 1]), lo = HexValue(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      out.push_back(static_cast<char>(16 * hi + lo));
      i += 2;
    } else if (plus_is_space && s[i] == '+') {
      out.push_back(' ');
    } else {
      out.push_back(s[i]);
    }
  }
  if (out.find('\0') != std::string::npos) return std::nullopt;
  return out;
}

// The value of `key` in a query string "a=1&b=2"; nullopt when absent.
std::optional<std::string> QueryValue(std::string_view query, std::string_view key) {
  while (!query.empty()) {
    const size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const size_t eq = pair.find('=');
    if (pair.substr(0, eq) == key) {
      return eq == std::string_view::npos ? std::string() : Unescape(pair.substr(eq + 1), true);
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return std::nullopt;
}

std::optional<std::string> CookieValue(std::string_view header, std::string_view key) {
  while (!header.empty()) {
    const size_t semi = header.find(';');
    std::string_view pair = header.substr(0, semi);
    while (!pair.empty() && pair.front() == ' ') pair.remove_prefix(1);
    const size_t eq = pair.find('=');
    if (eq != std::string_view::npos && pair.substr(0, eq) == key) {
      return std::string(pair.substr(eq + 1));
    }
    if (semi == std::string_view::npos) break;
    header.remove_prefix(semi + 1);
  }
  return std::nullopt;
}

// "host:port" or "[v6]:port" without the port.
std::string HostName(std::string_view host) {
  if (!host.empty() && host.front() == '[') {
    const size_t close = host.find(']');
    return Lower(host.substr(0, close == std::string_view::npos ? host.size() : close + 1));
  }
  return Lower(host.substr(0, host.find(':')));
}

const char* ContentType(const std::filesystem::path& path) {
  const std::string ext = Lower(path.extension().string());
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".txt" || ext == ".md") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

Response MakeResponse(const Request& req, http::status status, std::string body,
                      const char* type = "text/plain; charset=utf-8") {
  Response res{status, req.version()};
  res.set(http::field::server, kServerName);
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "no-cache");
  res.set("X-Content-Type-Options", "nosniff");
  res.set("X-Frame-Options", "DENY");
  res.set("Referrer-Policy", "no-referrer");
  res.keep_alive(req.keep_alive());
  const size_t size = body.size();
  if (req.method() != http::verb::head) res.body() = std::move(body);
  res.content_length(size);
  return res;
}

}  // namespace

class WsSession;
class HttpSession;

struct WebServer::Impl : std::enable_shared_from_this<WebServer::Impl> {
  Impl(WebServerOptions o, WelcomeFn w, TextFn t, std::shared_ptr<spdlog::logger> l)
      : options(std::move(o)), welcome(std::move(w)), on_text(std::move(t)), log(std::move(l)) {}

  // Server thread only. Declared before the io_context: the sessions its pending handlers hold
  // leave these maps when they are destroyed with it.
  std::map<SessionId, std::weak_ptr<WsSession>> sessions;
  std::map<uint64_t, std::weak_ptr<HttpSession>> http_sessions;
  SessionId next_session = 1;
  uint64_t next_http_session = 1;
  bool stopping = false;

  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  std::thread thread;
  std::promise<void> stopped;  // set when the server thread's loop has returned
  WebServerOptions options;
  WelcomeFn welcome;
  TextFn on_text;
  std::shared_ptr<spdlog::logger> log;
  int bound_port = 0;

  std::atomic<uint64_t> clients{0}, connections{0}, http_requests{0}, refused{0}, poses_sent{0},
      poses_skipped{0}, slow_disconnects{0};

  void Accept();
  void Shutdown();  // on the server thread: closes everything, so that the loop returns
  // Why `req` may not be served ("" when it may), and the cookie to set.
  std::string CheckAccess(const Request& req, bool websocket, bool* set_cookie) const;
  Response ServeFile(const Request& req, bool set_cookie);
};

// One page's WebSocket: reads its requests, writes its outbox (reliable messages in order, then
// the newest pose of each key).
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, std::shared_ptr<WebServer::Impl> server, WebServer::SessionId id)
      : ws_(std::move(socket)), server_(std::move(server)), id_(id) {}

  void Run(Request req) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, kServerName); }));
    ws_.read_message_max(kMaxPageMessageBytes);
    ws_.auto_fragment(false);
    ws_.async_accept(req,
                     [self = shared_from_this()](beast::error_code ec) { self->OnAccept(ec); });
  }

  void Enqueue(const PageMessage& m) {
    if (closing_ || !open_) return;
    const size_t size = m.data->size();
    if (!m.latest_key.empty()) {
      const auto it = latest_.find(m.latest_key);
      if (it != latest_.end()) {
        queued_bytes_ -= it->second.data->size();
        it->second = m;
        ++server_->poses_skipped;
      } else {
        latest_.emplace(m.latest_key, m);
        latest_order_.push_back(m.latest_key);
      }
    } else {
      queue_.push_back(m);
    }
    queued_bytes_ += size;
    if (queued_bytes_ > server_->options.client_queue_bytes + welcome_bytes_) {
      ++server_->slow_disconnects;
      server_->log->warn("page {} is {} bytes behind (web.client_queue_bytes): disconnected", id_,
                         queued_bytes_);
      closing_ = true;
      queue_.clear();
      latest_.clear();
      latest_order_.clear();
      // A write that is under way may never end (a page that does not read): the connection is
      // closed under it, which ends it.
      if (writing_) {
        Shutdown();
      } else {
        Close();
      }
      return;
    }
    if (!writing_) WriteNext();
  }

  // Ends the connection at once (the node stops).
  void Shutdown() {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }

 private:
  void OnAccept(beast::error_code ec) {
    if (ec || server_->stopping) return;
    open_ = true;
    server_->sessions[id_] = weak_from_this();
    ++server_->connections;
    server_->clients = server_->sessions.size();
    server_->log->info("page {} connected ({} now)", id_, server_->sessions.size());
    // The welcome (the scene and its meshes: megabytes for a robot with meshes) does not count
    // against client_queue_bytes: a page is too far behind only beyond it.
    const std::vector<PageMessage> welcome = server_->welcome();
    for (const PageMessage& m : welcome) welcome_bytes_ += m.data->size();
    for (const PageMessage& m : welcome) Enqueue(m);
    Read();
  }

  void Read() {
    ws_.async_read(in_,
                   [self = shared_from_this()](beast::error_code ec, size_t) { self->OnRead(ec); });
  }

  void OnRead(beast::error_code ec) {
    if (ec) {
      Closed(ec);
      return;
    }
    if (!ws_.got_text()) {
      Enqueue(Text(ErrorJson(std::nullopt, "binary messages are not read: send JSON text")));
    } else {
      server_->on_text(id_, beast::buffers_to_string(in_.data()));
    }
    in_.consume(in_.size());
    Read();
  }

  void WriteNext() {
    if (closing_) {
      writing_ = false;
      Close();
      return;
    }
    if (!queue_.empty()) {
      current_ = std::move(queue_.front());
      queue_.pop_front();
    } else if (!latest_order_.empty()) {
      const auto it = latest_.find(latest_order_.front());
      latest_order_.pop_front();
      current_ = std::move(it->second);
      latest_.erase(it);
    } else {
      writing_ = false;
      return;
    }
    writing_ = true;
    queued_bytes_ -= current_.data->size();
    const bool bulk = current_.data->size() >= kBulkMessageBytes;
    if (bulk != bulk_buffer_) {
      bulk_buffer_ = bulk;
      beast::error_code ignored;
      beast::get_lowest_layer(ws_).socket().set_option(
          net::socket_base::send_buffer_size(bulk ? kBulkSendBufferBytes : kPoseSendBufferBytes),
          ignored);
    }
    ws_.binary(current_.binary);
    ws_.async_write(
        net::buffer(*current_.data),
        [self = shared_from_this()](beast::error_code ec, size_t) { self->OnWrite(ec); });
  }

  void OnWrite(beast::error_code ec) {
    if (ec) {
      writing_ = false;
      Closed(ec);
      return;
    }
    if (!current_.latest_key.empty()) ++server_->poses_sent;
    current_ = PageMessage{};
    WriteNext();
  }

  void Close() {
    if (close_sent_) return;
    close_sent_ = true;
    ws_.async_close(websocket::close_reason(websocket::close_code::policy_error,
                                            "too slow: too far behind the stream"),
                    [self = shared_from_this()](beast::error_code) {});
  }

  void Closed(beast::error_code ec) {
    if (!open_) return;
    open_ = false;
    server_->sessions.erase(id_);
    server_->clients = server_->sessions.size();
    const bool normal = ec == websocket::error::closed || ec == net::error::eof ||
                        ec == net::error::connection_reset || ec == net::error::operation_aborted;
    server_->log->info("page {} disconnected{} ({} now)", id_, normal ? "" : ": " + ec.message(),
                       server_->sessions.size());
  }

  websocket::stream<beast::tcp_stream> ws_;
  std::shared_ptr<WebServer::Impl> server_;
  WebServer::SessionId id_;
  beast::flat_buffer in_;
  std::deque<PageMessage> queue_;
  std::map<std::string, PageMessage> latest_;
  std::deque<std::string> latest_order_;
  PageMessage current_;
  size_t queued_bytes_ = 0;
  size_t welcome_bytes_ = 0;  // what the page was sent on connecting
  bool open_ = false, writing_ = false, closing_ = false, close_sent_ = false;
  bool bulk_buffer_ = true;  // the socket's send buffer is the bulk one (it starts as the system's)
};

// One HTTP connection: file requests (keep-alive) until it becomes a WebSocket or closes.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, std::shared_ptr<WebServer::Impl> server)
      : stream_(std::move(socket)), server_(std::move(server)), id_(server_->next_http_session++) {}
  ~HttpSession() { server_->http_sessions.erase(id_); }

  void Start() {
    server_->http_sessions[id_] = weak_from_this();
    Read();
  }

  void Shutdown() {
    beast::error_code ec;
    stream_.socket().close(ec);
  }

 private:
  void Read() {
    parser_.emplace();
    parser_->header_limit(kMaxHeaderBytes);
    parser_->body_limit(kMaxRequestBodyBytes);
    stream_.expires_after(kRequestTimeout);
    http::async_read(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, size_t) { self->OnRead(ec); });
  }

  void OnRead(beast::error_code ec) {
    if (ec == http::error::end_of_stream) {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return;
    }
    if (ec) {
      if (ec != beast::error::timeout && ec != net::error::operation_aborted &&
          ec != net::error::connection_reset) {
        // A request that does not parse (too large, malformed): say so, then close.
        Request req;
        req.version(11);
        req.keep_alive(false);
        ++server_->refused;
        Write(MakeResponse(req, http::status::bad_request, "bad request: " + ec.message() + "\n"));
      }
      return;
    }
    Request req = parser_->release();
    ++server_->http_requests;
    const bool upgrade = websocket::is_upgrade(req);
    bool set_cookie = false;
    const std::string refusal = server_->CheckAccess(req, upgrade, &set_cookie);
    if (!refusal.empty()) {
      ++server_->refused;
      server_->log->warn("refused {} {}: {}", std::string(req.method_string()),
                         std::string(req.target().substr(0, req.target().find('?'))), refusal);
      Write(MakeResponse(req, http::status::forbidden, refusal + "\n"));
      return;
    }
    if (upgrade) {
      const std::string_view target = View(req.target());
      if (target.substr(0, target.find('?')) != "/ws") {
        ++server_->refused;
        Write(MakeResponse(req, http::status::not_found, "the WebSocket is at /ws\n"));
        return;
      }
      if (server_->sessions.size() >= static_cast<size_t>(server_->options.max_clients)) {
        ++server_->refused;
        Write(MakeResponse(req, http::status::service_unavailable,
                           std::to_string(server_->sessions.size()) +
                               " pages are connected, the most this console serves "
                               "(web.max_clients)\n"));
        return;
      }
      stream_.expires_never();
      const WebServer::SessionId id = server_->next_session++;
      std::make_shared<WsSession>(stream_.release_socket(), server_, id)->Run(std::move(req));
      return;
    }
    Write(server_->ServeFile(req, set_cookie));
  }

  void Write(Response res) {
    auto response = std::make_shared<Response>(std::move(res));
    http::async_write(stream_, *response,
                      [self = shared_from_this(), response](beast::error_code ec, size_t) {
                        if (ec) return;
                        if (!response->keep_alive()) {
                          self->stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
                          return;
                        }
                        self->Read();
                      });
  }

  beast::tcp_stream stream_;
  std::shared_ptr<WebServer::Impl> server_;
  uint64_t id_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

std::string WebServer::Impl::CheckAccess(const Request& req, bool websocket,
                                         bool* set_cookie) const {
  const std::string host = HostName(View(req[http::field::host]));
  if (options.token.empty() && !msgs::IsLoopbackHost(host)) {
    return "this console serves loopback names only (Host \"" + host +
           "\"): open it as http://127.0.0.1:PORT/";
  }
  if (websocket) {
    const std::string_view origin = View(req[http::field::origin]);
    if (!origin.empty()) {
      const size_t scheme = origin.find("://");
      const std::string origin_host =
          Lower(scheme == std::string_view::npos ? origin : origin.substr(scheme + 3));
      if (origin_host != Lower(View(req[http::field::host]))) {
        return "a page from another site (Origin \"" + std::string(origin) + "\") may not connect";
      }
    }
  }
  if (options.token.empty()) return "";
  const std::string_view target = View(req.target());
  const size_t question = target.find('?');
  if (question != std::string_view::npos) {
    const std::optional<std::string> token = QueryValue(target.substr(question + 1), "token");
    if (token) {
      if (!SameToken(*token, options.token)) return "wrong access token";
      *set_cookie = true;
      return "";
    }
  }
  const std::optional<std::string> cookie = CookieValue(View(req[http::field::cookie]), kCookie);
  if (cookie && SameToken(*cookie, options.token)) return "";
  return "this console needs its access token: open http://HOST:PORT/?token=TOKEN";
}

Response WebServer::Impl::ServeFile(const Request& req, bool set_cookie) {
  if (req.method() != http::verb::get && req.method() != http::verb::head) {
    ++refused;
    Response res =
        MakeResponse(req, http::status::method_not_allowed, "only GET and HEAD are served here\n");
    res.set(http::field::allow, "GET, HEAD");
    return res;
  }
  const std::string_view target = View(req.target());
  const std::optional<std::string> path = Unescape(target.substr(0, target.find('?')), false);
  // "//x" would name the absolute path "/x" once its first '/' is taken off.
  if (!path || path->empty() || path->front() != '/' || path->find("..") != std::string::npos ||
      path->find("//") != std::string::npos || path->find('\\') != std::string::npos) {
    ++refused;
    return MakeResponse(req, http::status::bad_request, "bad path\n");
  }
  std::filesystem::path file = std::filesystem::path(options.root) /
                               (*path == "/" ? std::string("index.html") : path->substr(1));
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) file /= "index.html";
  std::ifstream in(file, std::ios::binary);
  if (!std::filesystem::is_regular_file(file, ec) || !in) {
    ++refused;
    return MakeResponse(req, http::status::not_found, "no such file: " + *path + "\n");
  }
  std::ostringstream body;
  body << in.rdbuf();
  Response res = MakeResponse(req, http::status::ok, body.str(), ContentType(file));
  if (set_cookie) {
    res.set(http::field::set_cookie,
            std::string(kCookie) + "=" + options.token + "; HttpOnly; SameSite=Strict; Path=/");
  }
  return res;
}

void WebServer::Impl::Accept() {
  acceptor.async_accept(ioc, [self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
    if (ec == net::error::operation_aborted || self->stopping) return;
    if (!ec) std::make_shared<HttpSession>(std::move(socket), self)->Start();
    self->Accept();
  });
}

void WebServer::Impl::Shutdown() {
  stopping = true;
  beast::error_code ec;
  acceptor.close(ec);
  for (const auto& [id, weak] : sessions) {
    if (auto session = weak.lock()) session->Shutdown();
  }
  for (const auto& [id, weak] : http_sessions) {
    if (auto session = weak.lock()) session->Shutdown();
  }
}

WebServer::WebServer(WebServerOptions options, WelcomeFn welcome, TextFn on_text,
                     std::shared_ptr<spdlog::logger> log)
    : impl_(std::make_shared<Impl>(std::move(options), std::move(welcome), std::move(on_text),
                                   std::move(log))) {}

WebServer::~WebServer() { Stop(); }

void WebServer::Start() {
  Impl& s = *impl_;
  const std::string where = s.options.bind + ":" + std::to_string(s.options.port);
  beast::error_code ec;
  const net::ip::address address =
      net::ip::make_address(s.options.bind == "localhost" ? "127.0.0.1" : s.options.bind, ec);
  if (ec) throw std::runtime_error("web.bind: \"" + s.options.bind + "\" is not an IP address");
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(s.options.port));
  s.acceptor.open(endpoint.protocol(), ec);
  if (!ec) s.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(endpoint, ec);
  if (!ec) s.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
  s.bound_port = s.acceptor.local_endpoint().port();
  s.Accept();
  s.thread = std::thread([impl = impl_] {
    impl->ioc.run();
    impl->stopped.set_value();
  });
}

void WebServer::Stop() {
  if (!impl_ || !impl_->thread.joinable()) return;
  // Closing every socket lets each pending operation end, and then the loop returns by itself,
  // releasing the sessions; a loop that does not is stopped (and what it holds is left).
  std::future<void> stopped = impl_->stopped.get_future();
  net::post(impl_->ioc, [impl = impl_.get()] { impl->Shutdown(); });
  if (stopped.wait_for(std::chrono::seconds(2)) != std::future_status::ready) {
    impl_->log->warn("the web server did not stop within 2 s: stopping its loop");
    impl_->ioc.stop();
  }
  impl_->thread.join();
}

int WebServer::port() const { return impl_->bound_port; }

void WebServer::Broadcast(std::vector<PageMessage> messages) {
  if (messages.empty()) return;
  net::post(impl_->ioc, [impl = impl_, messages = std::move(messages)] {
    // Copied first: a session that closes while it is sent to leaves the map.
    std::vector<std::shared_ptr<WsSession>> open;
    for (const auto& [id, weak] : impl->sessions) {
      if (auto session = weak.lock()) open.push_back(std::move(session));
    }
    for (const auto& session : open) {
      for (const PageMessage& m : messages) session->Enqueue(m);
    }
  });
}

void WebServer::Send(SessionId id, PageMessage message) {
  net::post(impl_->ioc, [impl = impl_, id, message = std::move(message)] {
    const auto it = impl->sessions.find(id);
    if (it == impl->sessions.end()) return;
    if (auto session = it->second.lock()) session->Enqueue(message);
  });
}

WebServerCounters WebServer::counters() const {
  const Impl& s = *impl_;
  WebServerCounters c;
  c.clients = s.clients;
  c.connections = s.connections;
  c.http_requests = s.http_requests;
  c.refused = s.refused;
  c.poses_sent = s.poses_sent;
  c.poses_skipped = s.poses_skipped;
  c.slow_disconnects = s.slow_disconnects;
  return c;
}

}  // namespace kinema::web
