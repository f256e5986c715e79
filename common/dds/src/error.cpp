#include "quadsmc/dds/error.hpp"

#include <dds/dds.h>

#include <climits>
#include <type_traits>
#include <utility>

namespace quadsmc::dds {

static_assert(std::is_same_v<Handle, dds_entity_t>);
static_assert(std::is_same_v<ReturnCode, dds_return_t>);
static_assert(retcode::kOk == DDS_RETCODE_OK);
static_assert(retcode::kError == DDS_RETCODE_ERROR);
static_assert(retcode::kUnsupported == DDS_RETCODE_UNSUPPORTED);
static_assert(retcode::kBadParameter == DDS_RETCODE_BAD_PARAMETER);
static_assert(retcode::kPreconditionNotMet == DDS_RETCODE_PRECONDITION_NOT_MET);
static_assert(retcode::kOutOfResources == DDS_RETCODE_OUT_OF_RESOURCES);
static_assert(retcode::kNotEnabled == DDS_RETCODE_NOT_ENABLED);
static_assert(retcode::kImmutablePolicy == DDS_RETCODE_IMMUTABLE_POLICY);
static_assert(retcode::kInconsistentPolicy == DDS_RETCODE_INCONSISTENT_POLICY);
static_assert(retcode::kAlreadyDeleted == DDS_RETCODE_ALREADY_DELETED);
static_assert(retcode::kTimeout == DDS_RETCODE_TIMEOUT);
static_assert(retcode::kNoData == DDS_RETCODE_NO_DATA);
static_assert(retcode::kIllegalOperation == DDS_RETCODE_ILLEGAL_OPERATION);
static_assert(retcode::kNotAllowedBySecurity == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);

namespace {

std::string Describe(const std::string& call, ReturnCode rc, const std::string& context) {
  std::string text = call + ": " + RetcodeText(rc) + " (retcode " + std::to_string(rc) + ")";
  if (!context.empty()) {
    text += "; " + context;
  }
  return text;
}

}  // namespace

Error::Error(std::string call, ReturnCode rc, const std::string& context)
    : std::runtime_error(Describe(call, rc, context)),
      call_(std::move(call)),
      retcode_(rc),
      retcode_text_(RetcodeText(rc)) {}

std::string RetcodeText(ReturnCode rc) {
  // dds_strretcode takes the magnitude; -rc as the Cyclone docs write it (INT32_MIN is safe).
  const char* text = dds_strretcode(rc == INT32_MIN ? rc : -rc);
  return text != nullptr ? std::string(text) : std::string("unknown retcode");
}

std::int32_t Check(std::int32_t rc, const char* call, const std::string& context) {
  if (rc < 0) {
    throw Error(call, rc, context);
  }
  return rc;
}

}  // namespace quadsmc::dds
