// What every decoder fuzz target checks on one input (tests/fuzz/<type>_fuzz.cc calls
// FuzzDecoder with its message type and decoder):
//
//  1. Totality. The decoder and wire::PeekEnvelope either return or throw DecodeError, whose
//     field is within the message ("<type>" or "<type>.<key>"; "message..." for the envelope).
//     Any other exception is a finding, reported here; crashes, undefined behaviour, leaks, hangs
//     (-timeout) and unbounded allocation (-rss_limit_mb) are findings that the sanitizers and
//     libFuzzer report themselves.
//  2. Agreement. When the decoder accepts the input, PeekEnvelope accepts it too and reads the
//     same type tag and a version the decoder supports.
//  3. Round trip. What decoded re-encodes into a message that decodes again, and re-encoding
//     that gives the same bytes. Encode writes every field deterministically, so equal bytes mean
//     equal values (NaN metrics included): a decoder that accepts a value its own checks would
//     reject once re-encoded (say a float64 that overflows the float32 field) is caught here.
//
// A finding prints "fuzz finding: ..." and aborts, which libFuzzer turns into a crash report and
// a reproducer file.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <string_view>

#include "msgs/decode_error.h"
#include "msgs/wire/reader.h"

namespace kinema::msgs::fuzz {

[[noreturn]] inline void Finding(const std::string& what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// Runs `call`, returning its value, or nullopt (with the error in *error) on a DecodeError whose
// field is `field` or below it ("field.key", "field[3]"). Any other exception is a finding.
template <typename Call>
auto OnlyDecodeError(const std::string& field, Call&& call, std::string* error = nullptr)
    -> std::optional<decltype(call())> {
  try {
    return call();
  } catch (const DecodeError& e) {
    if (e.field() != field && e.field().rfind(field + ".", 0) != 0 &&
        e.field().rfind(field + "[", 0) != 0) {
      Finding(field + " threw a DecodeError naming the field \"" + e.field() + "\": " + e.what());
    }
    if (error != nullptr) *error = e.what();
    return std::nullopt;
  } catch (const std::exception& e) {
    Finding(field + " threw an exception other than DecodeError: " + e.what());
  } catch (...) {
    Finding(field + " threw something that is not a std::exception");
  }
}

template <typename Message, typename Decoder>
int FuzzDecoder(const uint8_t* data, size_t size, Decoder decode) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const std::optional<wire::Envelope> envelope =
      OnlyDecodeError("message", [&] { return wire::PeekEnvelope(bytes); });
  const std::optional<Message> message =
      OnlyDecodeError(Message::kType, [&] { return decode(bytes); });
  if (!message) return 0;

  if (!envelope || envelope->type != Message::kType || envelope->version < 1 ||
      envelope->version > Message::kVersion) {
    Finding(std::string(Message::kType) + " decoded, but PeekEnvelope " +
            (envelope ? "read type \"" + envelope->type + "\" version " +
                            std::to_string(envelope->version)
                      : std::string("rejected the message")));
  }

  const std::string encoded = Encode(*message);
  std::string error;
  const std::optional<Message> again = OnlyDecodeError(
      Message::kType, [&] { return decode(encoded); }, &error);
  if (!again) {
    Finding(std::string(Message::kType) + " decoded, but its re-encoding does not: " + error);
  }
  if (Encode(*again) != encoded) {
    Finding(std::string(Message::kType) + " changed value in an encode/decode round trip");
  }
  return 0;
}

}  // namespace kinema::msgs::fuzz
