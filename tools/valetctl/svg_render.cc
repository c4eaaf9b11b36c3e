#include "tools/valetctl/svg_render.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "common/xml_escape.h"

namespace valet::ctl {
namespace {

constexpr double kArenaPx = 800;   // the arena's side on the page
constexpr double kLeft = 50;
constexpr double kTop = 80;        // room for the title
constexpr double kLegendX = kLeft + kArenaPx + 40;
constexpr double kWidth = kLegendX + 300;
constexpr double kHeight = kTop + kArenaPx + 50;

struct StateStyle {
  const char* state;
  const char* fill;
  const char* text;  // label colour readable on `fill`
  const char* meaning;
};
constexpr StateStyle kStates[] = {
    {"free", "#e8f5e9", "#1b1b1b", "free"},
    {"reserved", "#ffe082", "#1b1b1b", "reserved (granted, not reached yet)"},
    {"occupied", "#ef6c00", "#ffffff", "occupied (a car stands on it)"},
    {"quarantined", "#8e24aa", "#ffffff", "quarantined (held by a lost car)"},
    {"blocked", "#424242", "#ffffff", "blocked by an operator"},
};

struct RoleStyle {
  const char* role;
  const char* stroke;
  const char* label;
};
constexpr RoleStyle kRoles[] = {
    {"dropoff", "#1565c0", "drop-off"}, {"pickup", "#00897b", "pick-up"},
    {"charging", "#c62828", "charging"}, {"parking", "#6d4c41", "parking"},
    {"none", "#9e9e9e", "lane / intersection"},
};

// One colour per car, in car-id order, for its badge and its path.
constexpr const char* kCarColours[] = {"#1e88e5", "#d81b60", "#43a047", "#fb8c00",
                                       "#5e35b1", "#00acc1", "#c0ca33", "#6d4c41"};

const StateStyle& StyleOf(const std::string& state) {
  for (const StateStyle& s : kStates) {
    if (state == s.state) return s;
  }
  return kStates[0];
}

const RoleStyle& RoleOf(const std::string& role) {
  for (const RoleStyle& r : kRoles) {
    if (role == r.role) return r;
  }
  return kRoles[4];
}

struct Frame {
  double extent = 100;  // simulator units shown along each side
  double scale() const { return kArenaPx / extent; }
  double X(double x) const { return kLeft + x * scale(); }
  double Y(double y) const { return kTop + (extent - y) * scale(); }  // y up → SVG y down
};

std::string BatteryText(double battery) {
  if (battery < 0) return "battery ?";
  return fmt::format("{}%", static_cast<int>(battery * 100 + 0.5));
}

}  // namespace

std::string RenderSvg(const Scene& scene) {
  Frame f;
  for (const SceneVertex& v : scene.vertices) f.extent = std::max({f.extent, v.x, v.y});
  const double r = std::max(scene.vertex_radius * f.scale(), 3.0);
  const double id_font = std::clamp(r * 0.75, 5.0, 14.0);
  const bool role_labels = r >= 12;  // dense lots: the outline colour alone says the role

  std::map<std::int32_t, const SceneVertex*> by_id;
  for (const SceneVertex& v : scene.vertices) by_id[v.id] = &v;
  std::vector<std::string> car_ids;
  for (const SceneCar& c : scene.cars) car_ids.push_back(c.id);
  for (const ScenePath& p : scene.paths) car_ids.push_back(p.car);
  std::sort(car_ids.begin(), car_ids.end());
  car_ids.erase(std::unique(car_ids.begin(), car_ids.end()), car_ids.end());
  auto colour_of = [&](const std::string& car) {
    const auto at = std::find(car_ids.begin(), car_ids.end(), car) - car_ids.begin();
    return kCarColours[static_cast<std::size_t>(at) % std::size(kCarColours)];
  };

  std::string s;
  s += R"(<?xml version="1.0" encoding="UTF-8"?>)" "\n";
  s += fmt::format(
      R"(<svg xmlns="http://www.w3.org/2000/svg" width="{0}" height="{1}" viewBox="0 0 {0} {1}" )"
      R"(font-family="DejaVu Sans, Helvetica, Arial, sans-serif">)" "\n",
      kWidth, kHeight);
  s += fmt::format("<title>{}</title>\n", XmlEscape("Valet lot " + scene.lot_name));
  s += fmt::format(R"(<rect x="0" y="0" width="{}" height="{}" fill="#ffffff"/>)" "\n", kWidth,
                   kHeight);
  s += fmt::format(R"(<text x="{}" y="32" font-size="22" font-weight="bold">{}</text>)" "\n",
                   kLeft, XmlEscape("Lot " + scene.lot_name));
  s += fmt::format(R"(<text x="{}" y="56" font-size="14" fill="#424242">{}</text>)" "\n", kLeft,
                   XmlEscape(scene.source + " · " + scene.when));

  // The arena, with a tick every 10 units along its bottom and left edges.
  s += fmt::format(
      R"(<rect x="{}" y="{}" width="{}" height="{}" fill="#fafafa" stroke="#757575" stroke-width="1.5"/>)"
      "\n",
      f.X(0), f.Y(f.extent), kArenaPx, kArenaPx);
  s += "<g font-size=\"10\" fill=\"#9e9e9e\">\n";
  for (int t = 0; t <= static_cast<int>(f.extent); t += 10) {
    s += fmt::format(R"(<text x="{}" y="{}" text-anchor="middle">{}</text>)" "\n", f.X(t),
                     f.Y(0) + 14, t);
    s += fmt::format(R"(<text x="{}" y="{}" text-anchor="end">{}</text>)" "\n", f.X(0) - 4,
                     f.Y(t) + 3, t);
  }
  s += "</g>\n";

  s += "<g id=\"edges\" stroke=\"#bdbdbd\" stroke-width=\"3\" stroke-linecap=\"round\">\n";
  for (const auto& [a, b] : scene.edges) {
    const auto va = by_id.find(a);
    const auto vb = by_id.find(b);
    if (va == by_id.end() || vb == by_id.end()) continue;
    s += fmt::format(R"(<line x1="{:.1f}" y1="{:.1f}" x2="{:.1f}" y2="{:.1f}"/>)" "\n",
                     f.X(va->second->x), f.Y(va->second->y), f.X(vb->second->x),
                     f.Y(vb->second->y));
  }
  s += "</g>\n";

  s += "<g id=\"grants\" fill=\"none\" stroke-width=\"6\" stroke-linejoin=\"round\" "
       "stroke-linecap=\"round\" opacity=\"0.75\">\n";
  for (const ScenePath& p : scene.paths) {
    std::string points;
    for (std::int32_t v : p.vertices) {
      const auto it = by_id.find(v);
      if (it == by_id.end()) continue;
      points += fmt::format("{:.1f},{:.1f} ", f.X(it->second->x), f.Y(it->second->y));
    }
    s += fmt::format(R"(<polyline points="{}" stroke="{}"><title>{}</title></polyline>)" "\n",
                     points, colour_of(p.car),
                     XmlEscape(fmt::format("grant {} of {}: ahead {}", p.grant, p.car,
                                           fmt::join(p.vertices, ","))));
  }
  s += "</g>\n";

  s += "<g id=\"vertices\">\n";
  for (const SceneVertex& v : scene.vertices) {
    const StateStyle& st = StyleOf(v.state);
    const RoleStyle& role = RoleOf(v.role);
    const bool has_role = v.role != "none";
    s += fmt::format(
        R"(<circle class="vertex" data-vertex="{}" data-state="{}" cx="{:.1f}" cy="{:.1f}" r="{:.1f}" fill="{}" stroke="{}" stroke-width="{}">)"
        "<title>{}</title></circle>\n",
        v.id, st.state, f.X(v.x), f.Y(v.y), r, st.fill, role.stroke, has_role ? 3.5 : 1.5,
        XmlEscape(fmt::format("vertex {} ({}) at {:g},{:g}: {}{}", v.id, role.label, v.x, v.y,
                              v.state, v.holder.empty() ? "" : " by " + v.holder)));
    s += fmt::format(
        R"(<text x="{:.1f}" y="{:.1f}" font-size="{:.1f}" font-weight="bold" text-anchor="middle" fill="{}">{}</text>)"
        "\n",
        f.X(v.x), f.Y(v.y) + id_font * 0.35, id_font, st.text, v.id);
    if (role_labels && has_role) {
      s += fmt::format(
          R"(<text x="{:.1f}" y="{:.1f}" font-size="11" text-anchor="middle" fill="{}">{}</text>)"
          "\n",
          f.X(v.x), f.Y(v.y) + r + 13, role.stroke, role.label);
    }
  }
  s += "</g>\n";

  // Cars: at their reported pose as an arrow along their heading, else at
  // the vertex they stand on; a badge above, in the car's colour; what a
  // waiting car waits for below it. Each car is one <g class="car"> whose
  // data-x/data-y is where it is drawn, so a page can follow it.
  s += "<g id=\"cars\" font-size=\"12\">\n";
  for (const SceneCar& c : scene.cars) {
    double cx = 0;
    double cy = 0;
    if (c.pose) {
      cx = f.X(c.pose->x);
      cy = f.Y(c.pose->y);
    } else {
      const auto it = by_id.find(c.vertex);
      if (it == by_id.end()) continue;
      cx = f.X(it->second->x);
      cy = f.Y(it->second->y);
    }
    const std::string label = c.id + " " + BatteryText(c.battery) +
                              (c.state.empty() || c.state == "idle" ? "" : " " + c.state) +
                              (c.stale ? " stale" : "");
    const double w = 8 + 7.0 * static_cast<double>(label.size());
    const double h = 18;
    const double x = cx - w / 2;
    const double y = cy - r - h - 3;
    s += fmt::format(
        R"(<g class="car{}" data-car="{}" data-state="{}" data-x="{:.1f}" data-y="{:.1f}"{}>)"
        "<title>{}</title>\n",
        c.stale ? " stale" : "", XmlEscape(c.id), XmlEscape(c.state), cx, cy,
        c.stale ? R"( opacity="0.45")" : "",
        XmlEscape(c.id + (c.state.empty() ? "" : " " + c.state) +
                  (c.pose ? fmt::format(" at {:.1f},{:.1f}", c.pose->x, c.pose->y)
                          : " on vertex " + std::to_string(c.vertex)) +
                  (c.stale ? " (not reporting)" : "") +
                  (c.waiting.empty() ? "" : " waits " + c.waiting)));
    if (c.pose) {
      // An arrow of the vertex radius's size; SVG's y is down, so the
      // heading (counter-clockwise, y up) turns clockwise on the page.
      const double a = -c.pose->heading_rad;
      const double len = std::max(r * 0.9, 6.0);
      auto at = [&](double along, double across) {
        return fmt::format("{:.1f},{:.1f}", cx + along * std::cos(a) - across * std::sin(a),
                           cy + along * std::sin(a) + across * std::cos(a));
      };
      s += fmt::format(
          R"(<polygon points="{} {} {} {}" fill="{}" stroke="#212121" stroke-width="1.5"{}/>)"
          "\n",
          at(len, 0), at(-len * 0.6, len * 0.6), at(-len * 0.3, 0), at(-len * 0.6, -len * 0.6),
          colour_of(c.id), c.stale ? R"( stroke-dasharray="3 2")" : "");
    }
    s += fmt::format(
        R"(<rect x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{}" rx="5" fill="{}" stroke="#212121"{}/>)"
        "\n",
        x, y, w, h, colour_of(c.id), c.stale ? R"( stroke-dasharray="4 3")" : "");
    s += fmt::format(
        R"(<text x="{:.1f}" y="{:.1f}" text-anchor="middle" fill="#ffffff" font-weight="bold">{}</text>)"
        "\n",
        x + w / 2, y + 13, XmlEscape(label));
    if (!c.waiting.empty()) {
      s += fmt::format(
          R"(<text class="waiting" x="{:.1f}" y="{:.1f}" text-anchor="middle" font-size="11" fill="#b71c1c">{}</text>)"
          "\n",
          cx, cy + r + 14, XmlEscape(c.waiting.size() > 60 ? c.waiting.substr(0, 57) + "..." : c.waiting));
    }
    s += "</g>\n";
  }
  s += "</g>\n";

  // Legend: rects and a polyline only (see the header's contract).
  double y = kTop;
  s += "<g id=\"legend\" font-size=\"13\">\n";
  s += fmt::format(R"(<text x="{}" y="{}" font-size="16" font-weight="bold">Legend</text>)" "\n",
                   kLegendX, y + 4);
  y += 24;
  s += fmt::format(R"(<text x="{}" y="{}" font-weight="bold">vertex state (fill)</text>)" "\n",
                   kLegendX, y);
  y += 8;
  for (const StateStyle& st : kStates) {
    s += fmt::format(
        R"(<rect x="{}" y="{}" width="18" height="18" rx="9" fill="{}" stroke="#616161"/>)" "\n",
        kLegendX, y, st.fill);
    s += fmt::format(R"(<text x="{}" y="{}">{}</text>)" "\n", kLegendX + 26, y + 14, st.meaning);
    y += 24;
  }
  y += 10;
  s += fmt::format(R"(<text x="{}" y="{}" font-weight="bold">role (outline)</text>)" "\n",
                   kLegendX, y);
  y += 8;
  for (const RoleStyle& role : kRoles) {
    s += fmt::format(
        R"(<rect x="{}" y="{}" width="18" height="18" rx="9" fill="#ffffff" stroke="{}" stroke-width="3"/>)"
        "\n",
        kLegendX, y, role.stroke);
    s += fmt::format(R"(<text x="{}" y="{}">{}</text>)" "\n", kLegendX + 26, y + 14, role.label);
    y += 24;
  }
  y += 10;
  s += fmt::format(R"(<text x="{}" y="{}" font-weight="bold">cars and grants</text>)" "\n",
                   kLegendX, y);
  y += 8;
  s += fmt::format(
      R"(<rect x="{}" y="{}" width="90" height="18" rx="5" fill="{}" stroke="#212121"/>)" "\n",
      kLegendX, y, kCarColours[0]);
  s += fmt::format(
      R"(<text x="{}" y="{}" fill="#ffffff" font-size="12" font-weight="bold">car-1 80%</text>)"
      "\n",
      kLegendX + 8, y + 13);
  s += fmt::format(R"(<text x="{}" y="{}">car, battery</text>)" "\n", kLegendX + 100, y + 14);
  y += 28;
  s += fmt::format(
      R"(<polyline points="{},{} {},{} {},{}" fill="none" stroke="{}" stroke-width="6" opacity="0.75"/>)"
      "\n",
      kLegendX, y + 12, kLegendX + 40, y + 12, kLegendX + 40, y, kCarColours[0]);
  s += fmt::format(R"(<text x="{}" y="{}">its grant, still ahead</text>)" "\n", kLegendX + 52,
                   y + 12);
  y += 34;
  s += fmt::format(R"(<text x="{}" y="{}" font-size="11" fill="#616161">)", kLegendX, y);
  s += fmt::format("circles: occupancy radius {:g} units", scene.vertex_radius);
  s += "</text>\n";
  s += fmt::format(R"(<text x="{}" y="{}" font-size="11" fill="#616161">)", kLegendX, y + 15);
  s += fmt::format("arena {:g} × {:g} units, y up", f.extent, f.extent);
  s += "</text>\n";
  s += "</g>\n</svg>\n";
  return s;
}

}  // namespace valet::ctl
