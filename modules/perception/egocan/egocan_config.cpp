// The `egocan:` section of config/perception.yaml (keys in config/README-perception.md). Start-up
// only.
#include <cmath>

#include "common/config/config.hpp"
#include "perception/egocan/egocan.hpp"

namespace quadpips::perception {

EgocanSettings egocan_settings_from_yaml(const config::Node& map) {
  map.expect_only({"cylinder_width", "cylinder_height", "cap_size", "v_fov_deg", "f_low", "upper_cap",
                   "attrition_fix", "same_surface", "newest_wins", "reference_floor_depth",
                   "label_tolerance", "label_max_age_s", "propagate_rate_hz", "depth_conditioning", "normals"});
  EgocanSettings s;
  EgocanConfig& e = s.egocan;
  e.cylinder_width = static_cast<int>(map.get_int_or("cylinder_width", e.cylinder_width, 16, 4096));
  e.cylinder_height = static_cast<int>(map.get_int_or("cylinder_height", e.cylinder_height, 8, 2048));
  e.cap_size = static_cast<int>(map.get_int_or("cap_size", e.cap_size, 16, msg::kFloorMaxSize));
  e.v_fov = map.get_double_or("v_fov_deg", 60.0, 45.0, 90.0) * M_PI / 180.0;
  e.f_low = map.get_double_or("f_low", 0.0, 0.0, 1e5);
  // The caps must take every point below (above) the band: their inscribed circle, radius
  // (cap_size / 2) / f_low in units of horizontal distance over |y|, must reach cot(v_fov / 2).
  const double reach = 0.5 * e.cap_size / e.resolved_f_low();
  const double need = 1.0 / std::tan(0.5 * e.v_fov);
  if (reach < need) {
    const double f_max = 0.5 * e.cap_size / need;
    (map.has("f_low") ? map.at("f_low") : map.at("v_fov_deg"))
        .fail("the caps would not cover everything below the cylinder band: f_low must be <= " +
              std::to_string(f_max) + " px for cap_size " + std::to_string(e.cap_size));
  }
  e.upper_cap = map.get_bool_or("upper_cap", e.upper_cap);
  const std::string fix = map.get_enum_or("attrition_fix", "splat", {"off", "subpixel", "splat"});
  e.attrition_fix = fix == "off" ? AttritionFix::kOff
                    : fix == "subpixel" ? AttritionFix::kSubpixel
                                        : AttritionFix::kSplat;
  e.same_surface = static_cast<float>(map.get_double_or("same_surface", e.same_surface, 0.0, 1.0));
  e.newest_wins = map.get_bool_or("newest_wins", e.newest_wins);
  e.reference_floor_depth = static_cast<float>(
      map.get_double_or("reference_floor_depth", e.reference_floor_depth, 0.05, 5.0));
  e.label_tolerance = static_cast<float>(map.get_double_or("label_tolerance", e.label_tolerance, 0.001, 0.5));
  s.label_max_age_s = map.get_double_or("label_max_age_s", s.label_max_age_s, 0.0, 10.0);
  s.propagate_rate_hz = map.get_double_or("propagate_rate_hz", s.propagate_rate_hz, 150.0, 1000.0);
  if (auto d = map.find("depth_conditioning")) s.depth = depth_conditioning_from_yaml(*d);
  if (auto n = map.find("normals")) s.normals = normals_from_yaml(*n);
  return s;
}

EgocanSettings load_egocan_settings(const std::string& path) {
  const config::Node root = config::Node::load_file(path);
  return egocan_settings_from_yaml(root.at("egocan"));
}

}  // namespace quadpips::perception
