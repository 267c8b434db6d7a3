#include "roomcast/common/protocol.hpp"

#include <fmt/format.h>

namespace roomcast {

std::string protocolVersionProblem(std::uint32_t theirs, std::string_view them,
                                   std::string_view us) {
  if (theirs == kProtocolVersion) return {};
  // 0 is what a message without the field reads as: a release from before versions were sent.
  const std::string what =
      theirs == 0 ? fmt::format(
                        "the {} sends no protocol version (a roomcast release older than "
                        "protocol 2)",
                        them)
                  : fmt::format("the {} speaks protocol version {}", them, theirs);
  return fmt::format("{}, this {} speaks {}: run the same roomcast release on both", what, us,
                     kProtocolVersion);
}

}  // namespace roomcast
