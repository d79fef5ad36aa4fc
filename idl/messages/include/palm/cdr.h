#pragma once
// palm's messages as the bytes DDS carries them: plain CDR (XCDR1), little endian, with the 4-byte
// encapsulation header (0x00 0x01 = CDR_LE, options 0x00 0x00), as both vendors put a @final type
// of idl/palm.idl on the wire. Used by the recorder, which stores these bytes in MCAP as `cdr`
// messages next to the IDL as `omgidl` schema. Encoded from the field lists of messages.h, so a
// field added there and in the IDL is encoded with no change here; a test checks the bytes against
// Fast DDS's own serialisation of every type.
//
// Rules (OMG DDS-XTypes 1.3, 7.4.1, version 1 encoding): every primitive is aligned to its size
// (at most 8) from the first byte after the encapsulation header, padding bytes are zero; bool is
// one byte, an enum four; a string is its length with the terminating NUL (uint32) then its bytes
// and the NUL; a fixed array is its elements in order.

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "palm/messages.h"

namespace palm::msg {

class CdrWriter {
 public:
  CdrWriter() { bytes_ = {0x00, 0x01, 0x00, 0x00}; }

  template <class V>
  void Put(const V& v) {
    if constexpr (std::is_enum_v<V>) {
      Put(static_cast<std::uint32_t>(v));
    } else if constexpr (std::is_same_v<V, bool>) {
      bytes_.push_back(v ? 1 : 0);
    } else if constexpr (std::is_arithmetic_v<V>) {
      Align(sizeof(V));
      const std::size_t at = bytes_.size();
      bytes_.resize(at + sizeof(V));
      std::memcpy(bytes_.data() + at, &v, sizeof(V));  // little endian hosts only (see below)
    } else if constexpr (std::is_same_v<V, std::string>) {
      const std::string s = v.size() > kNameLength ? v.substr(0, kNameLength) : v;
      Put(static_cast<std::uint32_t>(s.size() + 1));
      bytes_.insert(bytes_.end(), s.begin(), s.end());
      bytes_.push_back(0);
    } else {
      for (const auto& x : v) Put(x);  // std::array
    }
  }

  std::vector<std::uint8_t> Take() { return std::move(bytes_); }

 private:
  void Align(std::size_t n) {
    const std::size_t body = bytes_.size() - 4;  // alignment counts from after the header
    bytes_.resize(bytes_.size() + (n - body % n) % n, 0);
  }
  std::vector<std::uint8_t> bytes_;
};

static_assert(std::endian::native == std::endian::little, "palm's CDR encoder writes CDR_LE");

/// The CDR bytes of `m` with their encapsulation header, as a DDS writer sends them.
template <class M>
std::vector<std::uint8_t> EncodeCdr(const M& m) {
  CdrWriter w;
  ForEachField(m, [&](const char*, const auto& v) { w.Put(v); });
  return w.Take();
}

/// Reads what CdrWriter writes. Every read is bounds-checked: a short or malformed buffer sets
/// ok() false and reads zeros from there on.
class CdrReader {
 public:
  CdrReader(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {
    ok_ = n >= 4 && p[0] == 0x00 && p[1] == 0x01;  // CDR_LE (options bytes: padding, ignored)
    at_ = 4;
  }

  template <class V>
  void Get(V& v) {
    if constexpr (std::is_enum_v<V>) {
      std::uint32_t raw = 0;
      Get(raw);
      v = static_cast<V>(raw);
    } else if constexpr (std::is_same_v<V, bool>) {
      std::uint8_t b = 0;
      Raw(&b, 1);
      if (b > 1) ok_ = false;
      v = b == 1;
    } else if constexpr (std::is_arithmetic_v<V>) {
      const std::size_t body = at_ - 4;
      at_ += (sizeof(V) - body % sizeof(V)) % sizeof(V);
      v = V{};
      Raw(&v, sizeof(V));
    } else if constexpr (std::is_same_v<V, std::string>) {
      std::uint32_t len = 0;
      Get(len);
      v.clear();
      if (len == 0 || len > kNameLength + 1 || at_ + len > n_ || p_[at_ + len - 1] != 0) {
        ok_ = false;
        return;
      }
      v.assign(reinterpret_cast<const char*>(p_ + at_), len - 1);
      at_ += len;
    } else {
      for (auto& x : v) Get(x);
    }
  }
  bool ok() const { return ok_; }

 private:
  void Raw(void* out, std::size_t k) {
    if (!ok_ || at_ + k > n_) {
      ok_ = false;
      return;
    }
    std::memcpy(out, p_ + at_, k);
    at_ += k;
  }
  const std::uint8_t* p_;
  std::size_t n_, at_ = 0;
  bool ok_ = false;
};

/// Decodes CDR bytes (encapsulation header included) into `out`; false when they are short or
/// malformed (`out` is then unspecified).
template <class M>
bool DecodeCdr(const std::uint8_t* p, std::size_t n, M* out) {
  CdrReader r(p, n);
  ForEachField(*out, [&](const char*, auto& v) { r.Get(v); });
  return r.ok();
}

}  // namespace palm::msg
