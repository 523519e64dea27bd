// The table of output formats and the atomic file every writer writes through
// (softmanip/io/writers.hpp). A new format: its write function in a file of its own, declared
// below, and one line in output_formats().

#include "softmanip/io/writers.hpp"

#include "softmanip/io/mesh_io.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <random>
#include <sys/stat.h>
#include <unistd.h>

namespace softmanip::io {

// The writers of the table, each in its own file.
void write_json_output(const OutputData& data, const OutputTarget& target); // json_results.cpp
void write_vtu_output(const OutputData& data, const OutputTarget& target);  // vtk_writer.cpp
void write_pvd_output(const OutputData& data, const OutputTarget& target);  // vtk_writer.cpp
void write_picture_output(const OutputData& data, const OutputTarget& target); // below
void write_msh_output(const OutputData& data, const OutputTarget& target);     // below

const std::vector<OutputFormat>& output_formats() {
  // Pictures first: the order in which messages list the extensions.
  static const std::vector<OutputFormat> table = {
      {".png", "PNG picture (Cairo)", state | equilibrium | time_series | ik_result, true, false, false, write_picture_output},
      {".svg", "SVG picture (Cairo)", state | equilibrium | time_series | ik_result, true, false, false, write_picture_output},
      {".pdf", "PDF picture (Cairo)", state | equilibrium | time_series | ik_result, true, false, false, write_picture_output},
      {".json", "softmanip JSON result", equilibrium | time_series | ik_result, false, true, false, write_json_output},
      {".vtu", "VTK XML unstructured grid (the state; a series' last frame)",
       state | equilibrium | time_series | ik_result, false, false, false, write_vtu_output},
      {".pvd", "ParaView collection of .vtu frames", time_series, false, false, true, write_pvd_output},
      {".msh", "Gmsh MSH 4.1 ASCII mesh with its groups", mesh, false, false, false, write_msh_output},
  };
  return table;
}

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

const OutputFormat* find_output_format(const std::string& path) {
  const std::string ext = extension_of(path);
  for (const OutputFormat& f : output_formats())
    if (f.extension == ext) return &f;
  return nullptr;
}

std::vector<const OutputFormat*> output_formats_for(unsigned contents, bool pictures, bool data) {
  std::vector<const OutputFormat*> list;
  for (const OutputFormat& f : output_formats())
    if ((f.contents & contents) != 0 && (f.picture ? pictures : data)) list.push_back(&f);
  return list;
}

std::string extensions_text(const std::vector<const OutputFormat*>& formats) {
  std::string text;
  for (std::size_t k = 0; k < formats.size(); ++k)
    text += (k == 0 ? "" : k + 1 == formats.size() ? " or " : ", ") + std::string(formats[k]->extension);
  return text;
}

const OutputFormat& output_format_for(const std::string& path, Content content) {
  const OutputFormat* f = find_output_format(path);
  if (f == nullptr || !f->writes(content))
    throw InputError(path, "unsupported extension \"" + extension_of(path) + "\" (expected " +
                               extensions_text(output_formats_for(content)) + ")");
  return *f;
}

void write_output(const std::string& path, const OutputData& data) {
  if (path.empty()) throw InputError("path", "empty output path");
  const OutputFormat& f = output_format_for(path, data.content);
  if (data.scene == nullptr || data.model == nullptr) throw InputError(path, "no scene and model to write");
  require_replaceable(path);
  f.write(data, OutputTarget{path, {}});
}

// ---------------------------------------------------------------------------------------------
// AtomicFile

std::string hidden_sibling(const std::filesystem::path& path) {
  std::random_device rd;
  static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  std::string hidden = ".";
  hidden += path.filename().string();
  hidden += ".";
  for (int k = 0; k < 8; ++k) hidden += digits[rd() % 36];
  hidden += ".tmp";
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  return (dir / hidden).string();
}

void require_replaceable(const std::string& path) {
  // A file renamed into place replaces what is there: only a regular file ever is (a device, a
  // FIFO or a socket, also through a symlink, would be replaced by a regular file).
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return; // a new file
  if (S_ISDIR(st.st_mode)) throw WriteError(path, "it is a directory");
  if (!S_ISREG(st.st_mode)) throw WriteError(path, "it is not a regular file; outputs are written to regular files only");
}

AtomicFile::AtomicFile(const OutputTarget& target) : path_(target.path), buffer_(std::size_t(1) << 20) {
  if (!target.staged.empty()) {
    temporary_ = target.staged;
    fd_ = ::open(temporary_.c_str(), O_WRONLY | O_TRUNC | O_NOFOLLOW | O_CLOEXEC);
    if (fd_ < 0) throw WriteError(path_, std::strerror(errno));
    return;
  }
  require_replaceable(path_);
  const std::filesystem::path p(path_);
  for (int attempt = 0; attempt < 100 && fd_ < 0; ++attempt) {
    const std::string name = hidden_sibling(p);
    fd_ = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd_ >= 0) temporary_ = name;
    else if (errno != EEXIST) throw WriteError(path_, std::strerror(errno));
  }
  if (fd_ < 0) throw WriteError(path_, "no free temporary name");
  own_ = true;
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);
  if (own_) ::unlink(temporary_.c_str()); // not committed
}

void AtomicFile::flush() {
  std::size_t done = 0;
  while (done < used_) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, used_ - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw WriteError(path_, std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
  used_ = 0;
}

void AtomicFile::write(const char* data, std::size_t size) {
  if (fd_ < 0) throw WriteError(path_, "the file is closed");
  if (used_ + size > buffer_.size()) flush();
  if (size >= buffer_.size()) {
    std::size_t done = 0; // large blocks (a VTU's arrays) go straight to the file
    while (done < size) {
      const ssize_t n = ::write(fd_, data + done, size - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw WriteError(path_, std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
    return;
  }
  std::memcpy(buffer_.data() + used_, data, size);
  used_ += size;
}

void AtomicFile::commit() {
  flush();
  const int fd = fd_;
  fd_ = -1;
  const bool synced = ::fsync(fd) == 0;
  const int sync_error = errno;
  if (::close(fd) != 0) throw WriteError(path_, std::strerror(errno));
  if (!synced) throw WriteError(path_, std::strerror(sync_error));
  if (!own_) return; // the caller's staging renames it
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0) throw WriteError(path_, std::strerror(errno));
  own_ = false;
}

// ---------------------------------------------------------------------------------------------
// Pictures and meshes

void write_picture_output(const OutputData& d, const OutputTarget& target) {
  // render_scene writes atomically itself; a staged target (".name.XXXX.tmp.png") keeps the
  // extension that picks the format, and the caller reports its errors.
  if (!target.staged.empty()) {
    render_scene(*d.scene, *d.model, d.x, d.u, target.staged, d.picture);
    return;
  }
  try {
    render_scene(*d.scene, *d.model, d.x, d.u, target.path, d.picture);
  } catch (const InputError& e) {
    const std::string what = e.what(), prefix = e.path + ": ";
    throw WriteError(target.path, what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
  }
}

void write_msh_output(const OutputData& d, const OutputTarget& target) {
  AtomicFile f(target);
  f.write(gmsh_text(d.scene->mesh, d.scene->groups));
  f.commit();
}

} // namespace softmanip::io
