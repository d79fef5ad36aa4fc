#include "palm/bridge/dynamixel/bus.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace palm::bridge::dxl {

using std::chrono::microseconds;
using std::chrono::nanoseconds;
using Clock = std::chrono::steady_clock;

namespace {
// The answer size the quiet time after a miss is reckoned on: a finger's feedback block.
constexpr std::size_t kFeedbackParamsHint = 10;
}  // namespace

void BusOptions::Validate() const {
  if (baud <= 0) throw std::invalid_argument("DYNAMIXEL bus: baud must be > 0 [bit/s]");
  if (return_delay < microseconds(0) || return_delay > microseconds(508)) {
    throw std::invalid_argument("DYNAMIXEL bus: return_delay must be 0..508 [us]");
  }
  if (timeout_margin < microseconds(0) || timeout_margin > microseconds(1000000)) {
    throw std::invalid_argument("DYNAMIXEL bus: timeout_margin must be 0..1000000 [us]");
  }
}

const char* ToString(TxStatus s) {
  switch (s) {
    case TxStatus::kOk:
      return "ok";
    case TxStatus::kTimeout:
      return "timeout";
    case TxStatus::kLinkDown:
      return "link down";
    case TxStatus::kStatusError:
      return "status error";
    case TxStatus::kBadReply:
      return "bad reply";
    case TxStatus::kRefused:
      return "refused";
  }
  return "unknown";
}

DxlBus::DxlBus(SerialLink& link, BusOptions options) : link_(link), options_(options) {
  options_.Validate();
}

nanoseconds DxlBus::WireTime(std::size_t bytes) const {
  return nanoseconds(static_cast<std::int64_t>(bytes) * 10 * 1000000000LL / options_.baud);
}

TxStatus DxlBus::Transact(std::size_t n, std::span<const std::uint8_t> ids, std::size_t params,
                          std::span<std::uint8_t> out, std::span<ServoReply> replies,
                          std::size_t ping_params) {
  ++stats_.transactions;
  for (ServoReply& r : replies) r = ServoReply{};
  if (flush_before_next_) {
    // After a missed answer, a late one may still be coming: drop input until the line has been
    // quiet for one answer time (at most a few rounds), so that it is not taken for this one's.
    const auto quiet = std::chrono::duration_cast<microseconds>(
        options_.return_delay + WireTime(StatusPacketBytes(kFeedbackParamsHint)) +
        microseconds(100));
    link_.DiscardInput();
    for (int k = 0; k < 4; ++k) {
      const ReadResult r = link_.ReadSome(rx_.data(), rx_.size(), quiet);
      if (r.status != IoStatus::kOk) break;
    }
    decoder_.Reset();
    flush_before_next_ = false;
  }
  const std::size_t answer_params = ping_params != 0 ? ping_params : params;
  const nanoseconds expected =
      WireTime(n) + static_cast<std::int64_t>(ids.size()) *
                        (options_.return_delay + WireTime(StatusPacketBytes(answer_params)));
  const auto deadline = Clock::now() + expected + options_.timeout_margin;
  if (link_.WriteAll({tx_.data(), n}, std::chrono::duration_cast<microseconds>(
                                          expected + options_.timeout_margin)) != IoStatus::kOk) {
    ++stats_.link_errors;
    flush_before_next_ = true;
    return TxStatus::kLinkDown;
  }
  if (ids.empty()) return TxStatus::kOk;

  std::size_t missing = ids.size();
  bool status_error = false;
  while (missing > 0) {
    const auto now = Clock::now();
    if (now >= deadline) break;
    const auto wait = std::chrono::duration_cast<microseconds>(deadline - now) + microseconds(1);
    const ReadResult r = link_.ReadSome(rx_.data(), rx_.size(), wait);
    if (r.status == IoStatus::kDisconnected || r.status == IoStatus::kError) {
      ++stats_.link_errors;
      flush_before_next_ = true;
      return TxStatus::kLinkDown;
    }
    std::span<const std::uint8_t> in(rx_.data(), r.count);
    while (!in.empty() || decoder_.pending() > 0) {
      in = in.subspan(decoder_.Feed(in));
      bool any = false;
      while (decoder_.Next(&packet_)) {
        any = true;
        std::size_t slot = ids.size();
        for (std::size_t i = 0; i < ids.size(); ++i) {
          if (ids[i] == packet_.id && !replies[i].answered) {
            slot = i;
            break;
          }
        }
        if (slot == ids.size()) {
          ++stats_.wrong_id;
          continue;
        }
        // An answer with a result error may carry no data; one without must carry all of it.
        const bool result_ok = packet_.error.result() == ResultCode::kOk;
        if (result_ok && packet_.param_count != answer_params) {
          ++stats_.bad_replies;
          continue;
        }
        replies[slot].answered = true;
        replies[slot].error = packet_.error;
        if (!packet_.error.ok()) status_error = true;
        if (packet_.param_count == answer_params && params > 0 && ping_params == 0) {
          std::memcpy(out.data() + slot * params, packet_.params.data(), params);
        } else if (ping_params != 0 && packet_.param_count == ping_params) {
          std::memcpy(out.data(), packet_.params.data(), std::min(out.size(), ping_params));
        }
        --missing;
      }
      if (in.empty() && !any) break;
    }
  }
  if (missing > 0) {
    ++stats_.timeouts;
    flush_before_next_ = true;  // a late answer would otherwise be read as the next one
    return TxStatus::kTimeout;
  }
  return status_error ? TxStatus::kStatusError : TxStatus::kOk;
}

TxStatus DxlBus::Single(std::size_t n, std::uint8_t id, std::span<std::uint8_t> out,
                        ErrorByte* error) {
  if (n == 0) return TxStatus::kRefused;
  ServoReply reply;
  const std::uint8_t ids[1] = {id};
  const TxStatus s = Transact(n, ids, out.size(), out, {&reply, 1});
  if (error != nullptr) *error = reply.error;
  return s;
}

TxStatus DxlBus::Ping(std::uint8_t id, std::uint16_t* model_number, std::uint8_t* firmware,
                      ErrorByte* error) {
  const std::size_t n = EncodePing(id, tx_);
  if (n == 0 || id == kBroadcastId) return TxStatus::kRefused;
  std::uint8_t info[3] = {0, 0, 0};
  ServoReply reply;
  const std::uint8_t ids[1] = {id};
  const TxStatus s = Transact(n, ids, 0, info, {&reply, 1}, 3);
  if (error != nullptr) *error = reply.error;
  if (model_number != nullptr) *model_number = GetU16(info);
  if (firmware != nullptr) *firmware = info[2];
  return s;
}

TxStatus DxlBus::Read(std::uint8_t id, std::uint16_t address, std::span<std::uint8_t> out,
                      ErrorByte* error) {
  if (id == kBroadcastId) return TxStatus::kRefused;
  return Single(EncodeRead(id, address, static_cast<std::uint16_t>(out.size()), tx_), id, out,
                error);
}

TxStatus DxlBus::Write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                       ErrorByte* error) {
  const std::size_t n = EncodeWrite(id, address, data, tx_);
  if (n == 0) return TxStatus::kRefused;
  if (id == kBroadcastId) return Transact(n, {}, 0, {}, {});
  return Single(n, id, {}, error);
}

TxStatus DxlBus::WriteValue(std::uint8_t id, std::uint16_t address, std::size_t size,
                            std::int32_t value, ErrorByte* error) {
  if (size != 1 && size != 2 && size != 4) return TxStatus::kRefused;
  std::uint8_t b[4];
  PutValue(b, size, value);
  return Write(id, address, {b, size}, error);
}

TxStatus DxlBus::ReadValue(std::uint8_t id, std::uint16_t address, std::size_t size, bool is_signed,
                           std::int32_t* value, ErrorByte* error) {
  if (size != 1 && size != 2 && size != 4) return TxStatus::kRefused;
  std::uint8_t b[4] = {0, 0, 0, 0};
  ErrorByte e;
  const TxStatus s = Read(id, address, {b, size}, &e);
  if (error != nullptr) *error = e;
  // An answer with only the alert bit set carries the data (the alert says: read the error status).
  const bool has_data =
      s == TxStatus::kOk || (s == TxStatus::kStatusError && e.result() == ResultCode::kOk);
  if (has_data && value != nullptr) *value = GetValue(b, size, is_signed);
  return s;
}

TxStatus DxlBus::Reboot(std::uint8_t id, ErrorByte* error) {
  if (id == kBroadcastId) return TxStatus::kRefused;
  return Single(EncodeReboot(id, tx_), id, {}, error);
}

TxStatus DxlBus::SyncWrite(std::uint16_t address, std::uint16_t length,
                           std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data) {
  const std::size_t n = EncodeSyncWrite(address, length, ids, data, tx_);
  if (n == 0) return TxStatus::kRefused;
  return Transact(n, {}, 0, {}, {});
}

TxStatus DxlBus::SyncRead(std::uint16_t address, std::uint16_t length,
                          std::span<const std::uint8_t> ids, std::span<std::uint8_t> out,
                          std::span<ServoReply> replies) {
  if (out.size() != ids.size() * length || replies.size() != ids.size()) return TxStatus::kRefused;
  const std::size_t n = EncodeSyncRead(address, length, ids, tx_);
  if (n == 0) return TxStatus::kRefused;
  return Transact(n, ids, length, out, replies);
}

TxStatus DxlBus::SyncWriteRead(std::uint16_t write_address, std::uint16_t write_length,
                               std::span<const std::uint8_t> write_data, std::uint16_t read_address,
                               std::uint16_t read_length, std::span<const std::uint8_t> ids,
                               std::span<std::uint8_t> out, std::span<ServoReply> replies) {
  return SyncWriteRead(write_address, write_length, ids, write_data, read_address, read_length, ids,
                       out, replies);
}

TxStatus DxlBus::SyncWriteRead(std::uint16_t write_address, std::uint16_t write_length,
                               std::span<const std::uint8_t> write_ids,
                               std::span<const std::uint8_t> write_data, std::uint16_t read_address,
                               std::uint16_t read_length, std::span<const std::uint8_t> read_ids,
                               std::span<std::uint8_t> out, std::span<ServoReply> replies) {
  if (out.size() != read_ids.size() * read_length || replies.size() != read_ids.size()) {
    return TxStatus::kRefused;
  }
  const std::size_t n1 = EncodeSyncWrite(write_address, write_length, write_ids, write_data, tx_);
  if (n1 == 0) return TxStatus::kRefused;
  if (read_ids.empty()) return Transact(n1, {}, 0, {}, {});
  const std::size_t n2 =
      EncodeSyncRead(read_address, read_length, read_ids, std::span<std::uint8_t>(tx_).subspan(n1));
  if (n2 == 0) return TxStatus::kRefused;
  return Transact(n1 + n2, read_ids, read_length, out, replies);
}

}  // namespace palm::bridge::dxl
