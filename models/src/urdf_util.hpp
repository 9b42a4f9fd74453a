// Private helpers shared by robot.cpp and mjcf.cpp (not part of the public API).
#pragma once

#include <string>

#include <urdf_model/model.h>
#include <urdf_world/types.h>

namespace twin::models {

// urdf::parseURDF with urdfdom's console messages captured instead of printed.
// Returns null on failure, with the captured messages in *errors.
urdf::ModelInterfaceSharedPtr parse_urdf_text(const std::string& text, std::string* errors);

// "assets/link_2.stl" -> "link_2.stl" (meshes live in RobotDescription::assets_dir).
std::string mesh_basename(const std::string& filename);

}  // namespace twin::models
