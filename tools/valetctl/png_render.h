// Turns the SVG valetctl draws (svg_render.h) into a PNG through librsvg and
// cairo, scaled to fit a square of `size_px` with the SVG's aspect kept and a
// white background. Optional at build time: without librsvg2-dev the call
// says which Debian package to install.
#ifndef VALET_TOOLS_VALETCTL_PNG_RENDER_H_
#define VALET_TOOLS_VALETCTL_PNG_RENDER_H_

#include <string>

#include "common/status.h"

namespace valet::ctl {

// The width and height of the PNG written.
struct PngSize {
  int width_px = 0;
  int height_px = 0;
};

// The longer side of the PNG by default.
inline constexpr int kDefaultPngSizePx = 1000;

// True when this valetctl was built with librsvg + cairo.
bool PngAvailable();

// Renders `svg` into the PNG file `path`, its longer side `size_px` (16..8000).
// FAILED_PRECONDITION when built without librsvg (naming librsvg2-dev);
// INVALID_ARGUMENT for SVG librsvg refuses or a bad size; UNAVAILABLE when
// the file cannot be written.
Result<PngSize> WritePng(const std::string& svg, const std::string& path,
                         int size_px = kDefaultPngSizePx);

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_PNG_RENDER_H_
