// The format GUIDs of uvc_descriptors.hpp, byte for byte as the descriptor carries them. The
// table follows the Linux uvcvideo driver's (include/linux/usb/uvc.h): most are a FourCC in the
// first four bytes followed by the Microsoft media subtype suffix; Intel's SR300/F200 formats
// (INVZ, INZI, INVI) carry GUIDs of their own.
#include "drivers/usb/uvc_descriptors.hpp"

#include <cstdio>
#include <string>
#include <utility>

namespace respgate::uvc {

namespace {

constexpr UvcGuid media_subtype(std::uint8_t b0, std::uint8_t b1, std::uint8_t b2, std::uint8_t b3) {
  return {b0, b1, b2, b3, 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71};
}

struct KnownFormat {
  UvcGuid guid;
  UvcPixelCode code;
};

constexpr KnownFormat kKnownFormats[] = {
    {media_subtype('Z', '1', '6', ' '), UvcPixelCode::kZ16},
    {media_subtype('Y', '1', '6', ' '), UvcPixelCode::kY16},
    {media_subtype('Y', '8', ' ', ' '), UvcPixelCode::kY8},
    {media_subtype('G', 'R', 'E', 'Y'), UvcPixelCode::kGrey},
    {media_subtype('Y', '8', '0', '0'), UvcPixelCode::kY800},
    {media_subtype(0x32, 0x00, 0x00, 0x00), UvcPixelCode::kL8},
    {{0x32, 0x00, 0x00, 0x00, 0x02, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71},
     UvcPixelCode::kL8Infrared},
    {media_subtype('Y', '8', 'I', ' '), UvcPixelCode::kY8I},
    {media_subtype('Y', '1', '2', 'I'), UvcPixelCode::kY12I},
    {{'I', 'N', 'V', 'Z', 0x90, 0x2d, 0x58, 0x4a, 0x92, 0x0b, 0x77, 0x3f, 0x1f, 0x2c, 0x55, 0x6b}, UvcPixelCode::kInvz},
    {{'I', 'N', 'Z', 'I', 0x66, 0x1a, 0x42, 0xa2, 0x90, 0x65, 0xd0, 0x18, 0x14, 0xa8, 0xef, 0x8a}, UvcPixelCode::kInzi},
    {{'I', 'N', 'V', 'I', 0xdb, 0x57, 0x49, 0x5e, 0x8e, 0x3f, 0xf4, 0x79, 0x53, 0x2b, 0x94, 0x6f}, UvcPixelCode::kInvi},
    {media_subtype('Y', 'U', 'Y', '2'), UvcPixelCode::kYuy2},
    {media_subtype('U', 'Y', 'V', 'Y'), UvcPixelCode::kUyvy},
};

}  // namespace

UvcPixelCode identify_uvc_pixel_format(const UvcGuid& guid) noexcept {
  for (const KnownFormat& known : kKnownFormats) {
    if (known.guid == guid) return known.code;
  }
  return UvcPixelCode::kUnknown;
}

const char* to_string(UvcPixelCode code) noexcept {
  switch (code) {
    case UvcPixelCode::kUnknown: return "unknown";
    case UvcPixelCode::kZ16: return "Z16";
    case UvcPixelCode::kY16: return "Y16";
    case UvcPixelCode::kY8: return "Y8";
    case UvcPixelCode::kGrey: return "GREY";
    case UvcPixelCode::kY800: return "Y800";
    case UvcPixelCode::kL8: return "L8";
    case UvcPixelCode::kL8Infrared: return "L8_IR";
    case UvcPixelCode::kY8I: return "Y8I";
    case UvcPixelCode::kY12I: return "Y12I";
    case UvcPixelCode::kInvz: return "INVZ";
    case UvcPixelCode::kInzi: return "INZI";
    case UvcPixelCode::kInvi: return "INVI";
    case UvcPixelCode::kYuy2: return "YUY2";
    case UvcPixelCode::kUyvy: return "UYVY";
  }
  return "?";
}

std::string format_uvc_guid(const UvcGuid& g) {
  char text[40];
  std::snprintf(text, sizeof text, "%02x%02x%02x%02x-%02x%02x-%02x%02x-%02x%02x-%02x%02x%02x%02x%02x%02x", g[3], g[2],
                g[1], g[0], g[5], g[4], g[7], g[6], g[8], g[9], g[10], g[11], g[12], g[13], g[14], g[15]);
  return text;
}

namespace {
int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
}  // namespace

std::optional<UvcGuid> parse_uvc_guid(std::string_view text) {
  if (text.size() != 36) return std::nullopt;
  std::string hex;  // the 32 digits without the dashes, in the order shown
  for (std::size_t i = 0; i < text.size(); ++i) {
    const bool dash_place = i == 8 || i == 13 || i == 18 || i == 23;
    if (dash_place != (text[i] == '-')) return std::nullopt;
    if (!dash_place) hex += text[i];
  }
  UvcGuid shown{};
  for (std::size_t k = 0; k < shown.size(); ++k) {
    const int hi = hex_digit(hex[2 * k]), lo = hex_digit(hex[2 * k + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    shown[k] = static_cast<std::uint8_t>(16 * hi + lo);
  }
  // The first three groups are printed little endian (format_uvc_guid): turned back here.
  UvcGuid g = shown;
  std::swap(g[0], g[3]);
  std::swap(g[1], g[2]);
  std::swap(g[4], g[5]);
  std::swap(g[6], g[7]);
  return g;
}

}  // namespace respgate::uvc
