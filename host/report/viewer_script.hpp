// The viewer page's script, host/report/viewer.js, embedded at build time by
// host/report/embed_text.cmake (DESIGN §5: what the binary needs is built into it).
#pragma once

namespace nrmf::report {

extern const char* const kViewerScript;

}  // namespace nrmf::report
