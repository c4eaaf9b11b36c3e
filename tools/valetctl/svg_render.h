// Draws a Scene as SVG, to scale: the 100 × 100 arena (simulator units, y up,
// flipped for SVG's y down), each vertex as a circle of the lot's occupancy
// radius coloured by state and outlined by role, the edges, the cars with id
// and battery, each grant's remaining path as a polyline, and a legend.
//
// Contract the tests rely on: every <circle> is a vertex and every <line> an
// edge (the legend uses rects and polylines), so counting them checks the
// picture against the lot. Each vertex circle carries data-vertex (its id)
// and data-state; each car is one <g class="car"> with data-car, data-state
// and data-x/data-y (where it is drawn, in SVG px): the dashboard's page
// finds what was clicked and follows cars by them.
#ifndef VALET_TOOLS_VALETCTL_SVG_RENDER_H_
#define VALET_TOOLS_VALETCTL_SVG_RENDER_H_

#include <string>

#include "tools/valetctl/lot_scene.h"

namespace valet::ctl {

std::string RenderSvg(const Scene& scene);

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_SVG_RENDER_H_
