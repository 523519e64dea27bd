// Cell fields in the result JSON (--fields) and the VTK outputs: one state as a VTK XML
// UnstructuredGrid (.vtu, raw binary appended data) and a time series as a .pvd collection of
// .vtu files. Both go through the OutputTransaction like every other output.

#include "cli.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

namespace softmanip::cli {

using nlohmann::ordered_json;

namespace {
std::string unknown_field(const std::string& name, const std::vector<std::string>& known) {
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  const std::string best = closest_name(name, known);
  return "unknown field \"" + name + "\"" + (best.empty() ? "" : "; did you mean '" + best + "'?") +
         " (expected one of: " + list + ")";
}
} // namespace

void check_scalar_field_name(const std::string& option, const std::string& name) {
  const std::vector<std::string>& known = scalar_field_names();
  if (std::find(known.begin(), known.end(), name) == known.end()) throw InputError(option, unknown_field(name, known));
}

std::vector<std::string> parse_field_list(const std::string& option, const std::string& text) {
  const std::vector<std::string> known = json_field_names();
  std::vector<std::string> names;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty())
      throw InputError(option, "item " + std::to_string(names.size() + 1) + " is empty in \"" + text +
                                   "\" (expected a comma list such as energy_density,J,von_mises)");
    if (std::find(known.begin(), known.end(), item) == known.end()) throw InputError(option, unknown_field(item, known));
    if (std::find(names.begin(), names.end(), item) != names.end())
      throw InputError(option, "field \"" + item + "\" is listed twice");
    names.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (std::find(names.begin(), names.end(), "all") != names.end()) {
    if (names.size() > 1) throw InputError(option, "\"all\" already lists every field; give it alone");
    names = json_field_names();
    names.pop_back(); // "all"
  }
  return names;
}

std::vector<std::string> json_fields_for(const std::string& option, const std::string& output,
                                         const std::string& fields) {
  if (fields.empty()) return {};
  if (output.empty()) throw InputError("--fields", "needs a JSON " + option + " to write the fields into");
  const io::OutputFormat* format = io::find_output_format(output);
  if (format == nullptr || !format->record)
    throw InputError("--fields", "applies to JSON output; a " + extension_of(output) + " " + option +
                                     " always carries every field (energy_density, J, cauchy_stress, von_mises)");
  return parse_field_list("--fields", fields);
}

void stage_output(OutputTransaction& out, const std::string& option, const std::string& path,
                  const io::OutputData& data) {
  const io::OutputFormat* format = io::find_output_format(path); // validate_output_path accepted it
  if (format == nullptr) throw InputError(option, "unsupported extension \"" + extension_of(path) + "\"");
  const std::string temporary = out.stage(option, path);
  try {
    format->write(data, io::OutputTarget{path, temporary});
  } catch (const io::WriteError& e) {
    throw InputError(option, e.what());
  } catch (const InputError& e) {
    // The renderer names "--output" and the temporary file; report the option and file the user gave.
    throw InputError(option, "cannot write \"" + path + "\" (" + e.what() + ")");
  }
}

void stage_state(OutputTransaction& out, const std::string& option, const std::string& path, const Scene& scene,
                 const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  io::OutputData data = io::OutputData::of(io::state, scene, model, x, u);
  stage_output(out, option, path, data);
}

FrameNames pvd_frame_names(const std::string& pvd_path, std::size_t count) {
  const std::filesystem::path p(pvd_path);
  FrameNames f;
  f.folder = p.parent_path().string();
  f.prefix = p.stem().string() + "_";
  f.suffix = ".vtu";
  f.count = count;
  for (std::size_t c = count > 0 ? count - 1 : 0; c >= 10000; c /= 10) ++f.digits;
  return f;
}

PvdSeries::PvdSeries(OutputTransaction& out, const std::string& option, const std::string& pvd_path,
                     const FrameNames& frames)
    : out_(out), frames_(frames) {
  out_.stage_series(option, pvd_path, frames_);
  index_.emplace(out_.open_series_index());
  index_->write(io::pvd_header());
}

void PvdSeries::add(const Model& model, const Eigen::VectorXd& x, double time) {
  Writer w = out_.open_series_member(written_);
  write_vtu(w, model, x, cell_fields(model, x), time, true);
  w.close();
  index_->write(io::pvd_dataset(time, frames_.name(written_)));
  ++written_;
}

void PvdSeries::finish() {
  index_->write(io::pvd_footer());
  index_->close();
}

} // namespace softmanip::cli
