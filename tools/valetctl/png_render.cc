#include "tools/valetctl/png_render.h"

#include <algorithm>
#include <cmath>
#include <memory>

#ifdef VALETCTL_HAVE_RSVG
#include <cairo.h>
#include <librsvg/rsvg.h>
#endif

namespace valet::ctl {

#ifndef VALETCTL_HAVE_RSVG

bool PngAvailable() { return false; }

Result<PngSize> WritePng(const std::string&, const std::string& path, int) {
  return Status::FailedPrecondition(
      "cannot write " + path + ": this valetctl was built without librsvg; install Debian's "
      "librsvg2-dev (apt-get install librsvg2-dev) and rebuild, or use --svg FILE");
}

#else

namespace {

// Owners of the C handles, so every return path frees them.
struct HandleDeleter {
  void operator()(RsvgHandle* h) const { g_object_unref(h); }
};
struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};

std::string TakeMessage(GError* error) {
  std::string m = error != nullptr && error->message != nullptr ? error->message : "unknown error";
  if (error != nullptr) g_error_free(error);
  return m;
}

}  // namespace

bool PngAvailable() { return true; }

Result<PngSize> WritePng(const std::string& svg, const std::string& path, int size_px) {
  if (size_px < 16 || size_px > 8000) {
    return Status::InvalidArgument("PNG size must be 16 to 8000 px, got " +
                                   std::to_string(size_px));
  }
  GError* error = nullptr;
  std::unique_ptr<RsvgHandle, HandleDeleter> handle(rsvg_handle_new_from_data(
      reinterpret_cast<const guint8*>(svg.data()), svg.size(), &error));
  if (!handle) return Status::InvalidArgument("librsvg refused the SVG: " + TakeMessage(error));

  double svg_w = 0;
  double svg_h = 0;
  if (!rsvg_handle_get_intrinsic_size_in_pixels(handle.get(), &svg_w, &svg_h) || svg_w <= 0 ||
      svg_h <= 0) {
    return Status::InvalidArgument("the SVG has no width and height in pixels");
  }
  const double scale = size_px / std::max(svg_w, svg_h);
  const PngSize size{std::max(1, static_cast<int>(std::lround(svg_w * scale))),
                     std::max(1, static_cast<int>(std::lround(svg_h * scale)))};

  std::unique_ptr<cairo_surface_t, SurfaceDeleter> surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, size.width_px, size.height_px));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    return Status::Internal(std::string("cairo: ") +
                            cairo_status_to_string(cairo_surface_status(surface.get())));
  }
  std::unique_ptr<cairo_t, ContextDeleter> cr(cairo_create(surface.get()));
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  const RsvgRectangle viewport{0, 0, static_cast<double>(size.width_px),
                               static_cast<double>(size.height_px)};
  if (!rsvg_handle_render_document(handle.get(), cr.get(), &viewport, &error)) {
    return Status::InvalidArgument("librsvg could not draw the SVG: " + TakeMessage(error));
  }
  const cairo_status_t wrote = cairo_surface_write_to_png(surface.get(), path.c_str());
  if (wrote != CAIRO_STATUS_SUCCESS) {
    return Status::Unavailable("cannot write " + path + " (" + cairo_status_to_string(wrote) +
                               "); is its directory there and writable?");
  }
  return size;
}

#endif  // VALETCTL_HAVE_RSVG

}  // namespace valet::ctl
