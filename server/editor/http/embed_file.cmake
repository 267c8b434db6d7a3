# Writes OUTPUT: a C++ file defining `std::string_view NAME()` that returns the bytes of
# INPUT (the dashboard), so the page is part of the binary and nothing is loaded from disk.
file(READ "${INPUT}" content HEX)
string(LENGTH "${content}" hex_length)
math(EXPR byte_count "${hex_length} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "'\\\\x\\1'," bytes "${content}")
# Break the initialiser into lines of 16 bytes so compilers and diffs stay happy.
string(REGEX REPLACE "(('\\\\x[0-9a-f][0-9a-f]',){16})" "\\1\n  " bytes "${bytes}")
file(WRITE "${OUTPUT}.tmp"
"// Generated from ${INPUT} by embed_file.cmake: do not edit.
#include <string_view>

namespace ${NAMESPACE} {

namespace {
const char kBytes[] = {
  ${bytes}'\\0'};
}  // namespace

std::string_view ${NAME}() { return std::string_view(kBytes, ${byte_count}); }

}  // namespace ${NAMESPACE}
")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
