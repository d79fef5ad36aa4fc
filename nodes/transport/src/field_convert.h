#pragma once

// Field-by-field conversion between palm's message structs and a vendor's generated types. One
// template serves both vendors: the field lists of messages.h drive it, so a type's conversion is
// written once.

#include <array>
#include <cstddef>
#include <cstring>
#include <string>
#include <tuple>
#include <type_traits>

#include "palm/messages.h"

namespace palm::transport::detail {

template <class T>
struct IsStdArray : std::false_type {};
template <class T, std::size_t N>
struct IsStdArray<std::array<T, N>> : std::true_type {};

/// Copies one field value. Handles numbers, booleans and enums (by value), fixed-size arrays
/// (std::array or C arrays, elementwise), and bounded strings (std::string on palm's side; a
/// NUL-terminated char array or any type with c_str() and assignment from const char* on the
/// vendor's side; values longer than the bound are cut).
template <class T>
constexpr std::size_t ArraySize() {
  if constexpr (std::is_array_v<T>) {
    return std::extent_v<T>;
  } else {
    return std::tuple_size_v<T>;
  }
}

template <class From, class To>
void ConvertField(const From& from, To& to) {
  if constexpr (std::is_same_v<To, std::string>) {  // vendor string to palm
    if constexpr (std::is_array_v<From>) {
      to.assign(from, strnlen(from, sizeof(From)));
    } else {
      to = from.c_str();
    }
  } else if constexpr (std::is_same_v<From, std::string>) {  // palm string to vendor
    const std::string cut = from.substr(0, msg::kNameLength);
    if constexpr (std::is_array_v<To>) {
      static_assert(sizeof(To) == msg::kNameLength + 1, "bounded string size differs");
      std::memset(to, 0, sizeof(To));
      std::memcpy(to, cut.data(), cut.size());
    } else {
      to = cut.c_str();
    }
  } else if constexpr (std::is_arithmetic_v<From> || std::is_enum_v<From>) {
    to = static_cast<To>(from);
  } else if constexpr (IsStdArray<From>::value || std::is_array_v<From>) {
    static_assert(ArraySize<From>() == ArraySize<To>(), "array sizes differ");
    for (std::size_t i = 0; i < ArraySize<From>(); ++i) ConvertField(from[i], to[i]);
  } else {
    static_assert(sizeof(From) == 0, "no conversion for this field type");
  }
}

}  // namespace palm::transport::detail
