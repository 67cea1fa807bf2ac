#pragma once
// The console's web page (services/console/web/), embedded in the binary at build time by
// cmake/EmbedFiles.cmake: the service serves every asset itself and fetches nothing.

#include <cstddef>

namespace meshsense::console {

struct Asset {
  const char* path;          ///< URL path, e.g. "/console.js"
  const char* content_type;  ///< e.g. "text/javascript; charset=utf-8"
  const unsigned char* data;
  size_t size;
};

extern const Asset kAssets[];
extern const size_t kAssetCount;

}  // namespace meshsense::console
