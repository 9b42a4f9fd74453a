// The demo's index.html: the figures, the video, the stills and the plots of a
// report folder, each said for what it shows. Internal to the demo library.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace twin::demo {

using Captioned = std::vector<std::pair<std::string, std::string>>;  // file, caption

// `summary` is run_demo's; the stills are poses/FILE, the plots FILE under `dir`.
void write_report_page(const std::filesystem::path& dir, const nlohmann::json& summary, const Captioned& stills,
                       const Captioned& plots);

}  // namespace twin::demo
