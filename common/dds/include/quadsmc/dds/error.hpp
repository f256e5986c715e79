#pragma once
/// Errors of the Cyclone DDS wrapper: every negative Cyclone return code becomes a
/// quadsmc::dds::Error that names the C call, the code and its text (dds_strretcode).
/// This header does not include any Cyclone header.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace quadsmc::dds {

/// A Cyclone entity handle (dds_entity_t): > 0 is an entity, < 0 a DDS_RETCODE_* value.
using Handle = std::int32_t;
/// A Cyclone return code (dds_return_t): 0 or a count on success, < 0 a DDS_RETCODE_* value.
using ReturnCode = std::int32_t;

/// The DDS_RETCODE_* values (checked against dds/dds.h in error.cpp), for callers without dds.h.
namespace retcode {
inline constexpr ReturnCode kOk = 0;
inline constexpr ReturnCode kError = -1;
inline constexpr ReturnCode kUnsupported = -2;
inline constexpr ReturnCode kBadParameter = -3;
inline constexpr ReturnCode kPreconditionNotMet = -4;
inline constexpr ReturnCode kOutOfResources = -5;
inline constexpr ReturnCode kNotEnabled = -6;
inline constexpr ReturnCode kImmutablePolicy = -7;
inline constexpr ReturnCode kInconsistentPolicy = -8;
inline constexpr ReturnCode kAlreadyDeleted = -9;
inline constexpr ReturnCode kTimeout = -10;
inline constexpr ReturnCode kNoData = -11;
inline constexpr ReturnCode kIllegalOperation = -12;
inline constexpr ReturnCode kNotAllowedBySecurity = -13;
}  // namespace retcode

/// A failed Cyclone call. what() reads "dds_create_reader: Bad Parameter (retcode -3)", followed
/// by "; <context>" when the wrapper knows more (topic name, domain id, ...).
class Error : public std::runtime_error {
 public:
  Error(std::string call, ReturnCode rc, const std::string& context = {});

  /// The (negative) DDS_RETCODE_* value.
  [[nodiscard]] ReturnCode retcode() const noexcept { return retcode_; }
  /// The C function that failed, e.g. "dds_create_topic".
  [[nodiscard]] const std::string& call() const noexcept { return call_; }
  /// dds_strretcode(retcode), e.g. "Bad Parameter".
  [[nodiscard]] const std::string& retcode_text() const noexcept { return retcode_text_; }

 private:
  std::string call_;
  ReturnCode retcode_;
  std::string retcode_text_;
};

/// dds_strretcode(rc): the Cyclone text of a return code (sign ignored).
[[nodiscard]] std::string RetcodeText(ReturnCode rc);

/// Returns rc when rc >= 0 (a handle or a count); throws Error(call, rc, context) when rc < 0.
std::int32_t Check(std::int32_t rc, const char* call, const std::string& context = {});

}  // namespace quadsmc::dds
