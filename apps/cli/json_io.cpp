// JSON input and output of the command-line tool: staged (atomic) output files, result and frames
// JSON, and reading a scene, a statics result or a simulate frames file back for `render`.

#include "cli.hpp"
#include "json_numbers.hpp"

#include "core/json_tree.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sys/stat.h>
#include <iostream>
#include <random>
#include <unistd.h>
#include <sstream>

namespace softmanip::cli {

using nlohmann::json;
using nlohmann::ordered_json;

std::string excerpt(std::string_view text) { return detail::json_excerpt(text); }

// ---------------------------------------------------------------------------------------------
// Inputs and outputs of this run, compared by identity

namespace {

/// Which file a path names, for telling whether two paths are the same file: an existing file's
/// device and inode (reached through any spelling, symlink or hard link), or for a name that does
/// not exist yet its folder's device and inode and the name.
struct FileIdentity {
  dev_t device = 0;
  ino_t inode = 0;
  std::string name; ///< empty for an existing file
  bool operator==(const FileIdentity& o) const { return device == o.device && inode == o.inode && name == o.name; }
};

/// The path with dangling symlinks followed to the name they point to, so that a dangling symlink
/// and its target's name compare equal (an output replaces the symlink itself, but two outputs
/// naming the two are as surely a mistake as two spellings of one name).
std::filesystem::path resolve_new_name(const std::filesystem::path& path) {
  std::filesystem::path p = path;
  std::error_code ec;
  for (int hops = 0; hops < 40 && std::filesystem::is_symlink(p, ec); ++hops) {
    const std::filesystem::path target = std::filesystem::read_symlink(p, ec);
    if (ec) break;
    p = target.is_absolute() ? target : (p.has_parent_path() ? p.parent_path() : ".") / target;
  }
  return p;
}

std::optional<FileIdentity> file_identity(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) return FileIdentity{st.st_dev, st.st_ino, {}};
  const std::filesystem::path p = resolve_new_name(path);
  const std::filesystem::path folder = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  if (::stat(folder.c_str(), &st) != 0) return std::nullopt;
  return FileIdentity{st.st_dev, st.st_ino, p.filename().string()};
}

struct NotedFile {
  std::string option; ///< "" for an input
  std::string path;
  std::optional<FileIdentity> identity;
};
std::vector<NotedFile> g_inputs;  // this run's input files (one CLI invocation per process)
std::vector<NotedFile> g_outputs; // this run's outputs, as validated

/// What `st` is, for a message refusing it as an output: "a character device", "a FIFO", …
const char* file_kind(const struct stat& st) {
  if (S_ISCHR(st.st_mode)) return "a character device";
  if (S_ISBLK(st.st_mode)) return "a block device";
  if (S_ISFIFO(st.st_mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  if (S_ISDIR(st.st_mode)) return "a directory";
  return "not a regular file";
}

} // namespace

void note_input(const std::string& path) {
  if (!path.empty() && path != "default") g_inputs.push_back({"", path, file_identity(path)});
}

void require_not_an_input(const std::string& option, const std::string& path) {
  const std::optional<FileIdentity> id = file_identity(path);
  for (const NotedFile& input : g_inputs)
    if (input.path == path || (id && input.identity == id))
      throw InputError(option, "\"" + path + "\" is an input of this run (" + input.path +
                                   "); refusing to overwrite it: write the result elsewhere");
}

void require_replaceable_file(const std::string& option, const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return; // a new file (the folder is checked by validate_output_path)
  const std::string shown = "\"" + path + "\"";
  struct stat link {};
  const bool via_link = ::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode);
  if (S_ISDIR(st.st_mode)) throw InputError(option, shown + " is a directory");
  // An output is renamed into place: a device, FIFO or socket would be replaced by a regular file
  // (and /dev/null with it, for root), so only a regular file is ever replaced.
  if (!S_ISREG(st.st_mode))
    throw InputError(option, shown + " is " + (via_link ? "a symbolic link to " : "") + file_kind(st) +
                                 ", not a regular file; outputs are written to regular files only (leave the "
                                 "option out to write nothing)");
  if (::access(path.c_str(), W_OK) != 0) throw InputError(option, "cannot write " + shown + ": the file is not writable");
  // access() grants root everything: a file whose write bits are all cleared was marked read-only
  // by its owner, and is never replaced (by root either).
  if ((st.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0)
    throw InputError(option, "cannot write " + shown + ": the file is marked read-only (no write permission bits)");
}

void note_output(const std::string& option, const std::string& path) {
  NotedFile output{option, path, file_identity(path)};
  for (const NotedFile& other : g_outputs) {
    if (other.option == option && other.path == path) return; // validated twice
    if (other.path == path || (output.identity && other.identity == output.identity))
      throw InputError(option, "\"" + path + "\" is the same file as " + other.option + " \"" + other.path +
                                   "\"; give each output its own file");
  }
  g_outputs.push_back(std::move(output));
}

void require_distinct_outputs(const std::string& option_a, const std::string& a, const std::string& option_b,
                              const std::string& b) {
  if (a.empty() || b.empty()) return;
  const std::optional<FileIdentity> ia = file_identity(a), ib = file_identity(b);
  if (a == b || (ia && ia == ib))
    throw InputError(option_b, "\"" + b + "\" is the same file as " + option_a + " \"" + a +
                                   "\"; give each output its own file");
}

void validate_output_path(const std::string& option, const std::string& path, OutputKind kind) {
  if (path.empty()) throw InputError(option, "empty output path");
  require_not_an_input(option, path);
  const std::string shown = "\"" + path + "\"";
  // The formats each kind of output accepts come from the library's table (io/writers.hpp).
  struct Accepts {
    unsigned contents;
    bool pictures, data;
  };
  const Accepts accepts = [&]() -> Accepts {
    switch (kind) {
    case OutputKind::json: return {io::equilibrium | io::time_series | io::ik_result, false, true};
    case OutputKind::mesh: return {io::mesh, false, true};
    case OutputKind::picture: return {io::state, true, false};
    case OutputKind::state: return {io::equilibrium | io::ik_result, false, true};
    case OutputKind::frames: return {io::time_series, false, true};
    case OutputKind::picture_or_vtu: return {io::state, true, true};
    }
    return {0, false, false};
  }();
  std::vector<const io::OutputFormat*> formats = io::output_formats_for(accepts.contents, accepts.pictures, accepts.data);
  if (kind == OutputKind::json)
    formats.erase(std::remove_if(formats.begin(), formats.end(), [](const io::OutputFormat* f) { return !f->record; }),
                  formats.end());
  const io::OutputFormat* format = io::find_output_format(path);
  if (std::find(formats.begin(), formats.end(), format) == formats.end())
    throw InputError(option, "unsupported extension \"" + extension_of(path) + "\" of " + shown + " (expected " +
                                 io::extensions_text(formats) + ")");

  const std::filesystem::path p(path);
  std::error_code ec;
  const std::filesystem::path parent = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  const std::string folder = "directory \"" + parent.string() + "\"";
  if (std::filesystem::is_directory(p, ec)) throw InputError(option, shown + " is a directory");
  if (!std::filesystem::is_directory(parent, ec))
    throw InputError(option, "cannot write " + shown + ": " + folder + " does not exist");
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    throw InputError(option, "cannot write " + shown + ": " + folder + " is not writable");
  // As for files (require_replaceable_file): access() grants root everything, but a folder with
  // all write bits cleared was marked read-only by its owner, and nothing is created in it (by
  // root either).
  using std::filesystem::perms;
  const perms folder_perms = std::filesystem::status(parent, ec).permissions();
  if (!ec && (folder_perms & (perms::owner_write | perms::group_write | perms::others_write)) == perms::none)
    throw InputError(option, "cannot write " + shown + ": " + folder + " is marked read-only (no write permission bits)");
  require_replaceable_file(option, path);
  note_output(option, path);
}


std::size_t FrameNames::index_of(const std::string& name) const {
  if (name.size() != prefix.size() + digits + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
    return npos;
  std::size_t k = 0;
  for (std::size_t i = prefix.size(); i < prefix.size() + digits; ++i) {
    if (name[i] < '0' || name[i] > '9') return npos;
    k = 10 * k + static_cast<std::size_t>(name[i] - '0');
  }
  return k < count ? k : npos;
}

std::string FrameNames::name(std::size_t k) const {
  std::string number = std::to_string(k);
  number.insert(0, digits > number.size() ? digits - number.size() : 0, '0');
  return prefix + number + suffix;
}

std::string FrameNames::path(std::size_t k) const { return (std::filesystem::path(folder) / name(k)).string(); }

void check_frame_files(const std::string& option, const std::string& collection, const FrameNames& frames) {
  const std::filesystem::path folder = frames.folder.empty() ? std::filesystem::path(".") : std::filesystem::path(frames.folder);
  struct stat folder_st {};
  if (::stat(folder.c_str(), &folder_st) != 0) return; // validate_output_path refused the collection already
  const auto refuse = [&](std::size_t k, const NotedFile& other) {
    return InputError(option, "frame file \"" + frames.path(k) + "\" of \"" + collection + "\" is the same file as " +
                                  (other.option.empty() ? std::string("the input") : other.option) + " \"" +
                                  other.path + "\"; give each output its own file");
  };
  // The other files of this run, by identity: a new name in the frames' folder that is a frame's
  // name, or an existing file that one of the existing frame files (found below) also is.
  std::vector<const NotedFile*> existing;
  for (const std::vector<NotedFile>* list : {&g_inputs, &g_outputs})
    for (const NotedFile& f : *list) {
      if (!f.identity) continue;
      if (f.identity->name.empty()) existing.push_back(&f);
      else if (f.identity->device == folder_st.st_dev && f.identity->inode == folder_st.st_ino)
        if (const std::size_t k = frames.index_of(f.identity->name); k != FrameNames::npos) throw refuse(k, f);
    }
  // One pass over the folder, not one look-up per frame (a 2M-step run has 2M frame names): the
  // frame files that exist already must be replaceable regular files and no other file of this run.
  std::error_code ec;
  for (std::filesystem::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const std::size_t k = frames.index_of(name);
    if (k == FrameNames::npos) continue;
    const std::string path = frames.path(k);
    require_replaceable_file(option, path);
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) continue;
    for (const NotedFile* f : existing)
      if (f->identity->device == st.st_dev && f->identity->inode == st.st_ino) throw refuse(k, *f);
  }
  if (ec) throw InputError(option, "cannot list directory \"" + folder.string() + "\": " + ec.message());
}

// ---------------------------------------------------------------------------------------------
// Staged output files

// Every staged temporary is also on a list that a signal handler can walk: nodes are built fully
// before they are published by one atomic store of the head, never freed (a few dozen bytes per
// staged file, for the life of the process) and only flagged dead, so the handler never sees a
// half-made node or a freed one, and it calls nothing but unlink (async-signal-safe).
struct TrackedTemporary {
  char* path;
  std::atomic<bool> live;
  TrackedTemporary* next;
};

// A staged series (a .pvd and its frames) lives in one hidden folder. The signal handler and the
// destructor remove its files by name, built in a buffer allocated when the series was staged:
// "<folder>/<prefix><k zero-padded to digits><suffix>" for k < created, and "<folder>/<index>".
struct TrackedSeries {
  char* folder;      ///< the staging folder
  char* buffer;      ///< room for folder + "/" + the longest member name + NUL
  char* prefix;
  char* suffix;
  char* index;       ///< the index file's name in the folder
  std::size_t digits;
  std::atomic<std::size_t> created; ///< members 0 … created−1 may exist (counted before each is made)
  std::atomic<bool> live;
  TrackedSeries* next;
};

namespace {
std::atomic<TrackedSeries*> g_series{nullptr};

char* copy_text(const std::string& text) {
  char* copy = new char[text.size() + 1];
  std::memcpy(copy, text.c_str(), text.size() + 1);
  return copy;
}

/// Writes "<folder>/<name>" into the series' buffer (no allocation: signal handlers, destructors).
const char* series_path(TrackedSeries& s, const char* name) {
  char* out = s.buffer;
  for (const char* c = s.folder; *c; ++c) *out++ = *c;
  *out++ = '/';
  for (const char* c = name; *c; ++c) *out++ = *c;
  *out = '\0';
  return s.buffer;
}

/// Writes the path of member k into the series' buffer (async-signal-safe).
const char* series_member_path(TrackedSeries& s, std::size_t k) {
  char digits[24];
  std::size_t n = 0;
  do {
    digits[n++] = static_cast<char>('0' + k % 10);
    k /= 10;
  } while (k > 0);
  while (n < s.digits && n < sizeof digits) digits[n++] = '0';
  char* out = s.buffer;
  for (const char* c = s.folder; *c; ++c) *out++ = *c;
  *out++ = '/';
  for (const char* c = s.prefix; *c; ++c) *out++ = *c;
  while (n > 0) *out++ = digits[--n];
  for (const char* c = s.suffix; *c; ++c) *out++ = *c;
  *out = '\0';
  return s.buffer;
}

/// Removes the staging folder with whatever it still holds (members renamed away are simply
/// missing). Calls only unlink and rmdir: used by the signal handler and by destructors.
void remove_series_folder(TrackedSeries& s) {
  const std::size_t created = s.created.load();
  for (std::size_t k = 0; k < created; ++k) ::unlink(series_member_path(s, k));
  ::unlink(series_path(s, s.index));
  ::rmdir(s.folder);
}
} // namespace

namespace {
std::atomic<TrackedTemporary*> g_temporaries{nullptr};

TrackedTemporary* track_temporary(const std::string& path) {
  char* copy = new char[path.size() + 1];
  std::memcpy(copy, path.c_str(), path.size() + 1);
  auto* node = new TrackedTemporary{copy, {true}, g_temporaries.load()};
  g_temporaries.store(node);
  return node;
}

void untrack(TrackedTemporary* node) {
  if (node) node->live.store(false);
}

extern "C" void remove_temporaries_and_reraise(int sig) {
  for (TrackedTemporary* t = g_temporaries.load(); t; t = t->next)
    if (t->live.load()) ::unlink(t->path);
  for (TrackedSeries* t = g_series.load(); t; t = t->next)
    if (t->live.load()) remove_series_folder(*t);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}
} // namespace

void remove_temporaries_on_interrupt() {
  struct sigaction action {};
  action.sa_handler = remove_temporaries_and_reraise;
  sigemptyset(&action.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &action, nullptr);
}


namespace {

/// Creates a new, empty file next to `path` under a random name (O_CREAT | O_EXCL | O_NOFOLLOW:
/// never an existing file, never through a symlink) and returns its name.
std::string create_temporary(const std::string& option, const std::string& path) {
  const std::filesystem::path p(path);
  const io::OutputFormat* format = io::find_output_format(path);
  const std::string suffix = format && format->picture ? ".tmp" + extension_of(path) : ".tmp";
  const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  std::random_device rd;
  static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string tag;
    for (int k = 0; k < 8; ++k) tag += digits[rd() % 36];
    std::string hidden = "."; // appended: GCC 12 flags "." + std::string (an insert) with a false -Wrestrict
    hidden += p.filename().string();
    const std::string name = (dir / (hidden + "." + tag + suffix)).string();
    const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return name;
    }
    if (errno != EEXIST) throw InputError(option, "cannot write \"" + path + "\": " + std::strerror(errno));
  }
  throw InputError(option, "cannot write \"" + path + "\": no free temporary name");
}

/// Writes all of `text` to the file `name` (which this run created), then fsync.
void write_all(const std::string& option, const std::string& path, const std::string& name, const std::string& text) {
  const int fd = ::open(name.c_str(), O_WRONLY | O_TRUNC | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) throw InputError(option, "cannot write \"" + path + "\": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string reason = std::strerror(errno);
      ::close(fd);
      throw InputError(option, "cannot write \"" + path + "\": " + reason);
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const std::string reason = std::strerror(errno);
  if (::close(fd) != 0 || !synced) throw InputError(option, "cannot write \"" + path + "\": " + reason);
}

/// fsync of a finished file (pictures are written by the renderer).
void sync_file(const std::string& option, const std::string& path, const std::string& name) {
  const int fd = ::open(name.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) throw InputError(option, "cannot write \"" + path + "\": " + std::strerror(errno));
  const bool synced = ::fsync(fd) == 0;
  const std::string reason = std::strerror(errno);
  ::close(fd);
  if (!synced) throw InputError(option, "cannot write \"" + path + "\": " + reason);
}

} // namespace

std::string OutputTransaction::stage(const std::string& option, const std::string& path) {
  require_not_an_input(option, path);
  std::string temporary = create_temporary(option, path);
  staged_.push_back({option, path, temporary, track_temporary(temporary)});
  return temporary;
}

Writer OutputTransaction::open(const std::string& option, const std::string& path) {
  return Writer(option, path, stage(option, path));
}

Writer::Writer(std::string option, std::string path, const std::string& temporary)
    : option_(std::move(option)), path_(std::move(path)), buffer_(std::size_t(1) << 20) {
  fd_ = ::open(temporary.c_str(), O_WRONLY | O_TRUNC | O_NOFOLLOW | O_CLOEXEC);
  if (fd_ < 0) throw InputError(option_, "cannot write \"" + path_ + "\": " + std::strerror(errno));
}

Writer::Writer(Writer&& o) noexcept
    : option_(std::move(o.option_)), path_(std::move(o.path_)), fd_(o.fd_), sync_(o.sync_),
      buffer_(std::move(o.buffer_)), used_(o.used_) {
  o.fd_ = -1;
}

Writer::~Writer() {
  if (fd_ >= 0) ::close(fd_); // unfinished: the transaction removes the file
}

void Writer::write(const char* data, std::size_t size) {
  if (fd_ < 0) throw InputError(option_, "cannot write \"" + path_ + "\": the file is closed");
  if (used_ + size > buffer_.size()) flush();
  if (size >= buffer_.size()) {
    // Large blocks (a VTU's arrays) go straight to the file.
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd_, data + done, size - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw InputError(option_, "cannot write \"" + path_ + "\": " + std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
    return;
  }
  std::memcpy(buffer_.data() + used_, data, size);
  used_ += size;
}

void Writer::flush() {
  std::size_t done = 0;
  while (done < used_) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, used_ - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw InputError(option_, "cannot write \"" + path_ + "\": " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
  used_ = 0;
}

void Writer::close() {
  if (fd_ < 0) return;
  flush();
  const int fd = fd_;
  fd_ = -1;
  if (sync_ && ::fsync(fd) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    throw InputError(option_, "cannot write \"" + path_ + "\": " + reason);
  }
  if (::close(fd) != 0) throw InputError(option_, "cannot write \"" + path_ + "\": " + std::strerror(errno));
}

void OutputTransaction::write_json(const std::string& option, const std::string& path, const ordered_json& j) {
  const std::string temporary = stage(option, path);
  write_all(option, path, temporary, json_text(j));
}

void OutputTransaction::write_text(const std::string& option, const std::string& path, const std::string& text) {
  const std::string temporary = stage(option, path);
  write_all(option, path, temporary, text);
}

OutputTransaction::~OutputTransaction() {
  for (const Staged& s : staged_) {
    untrack(s.tracked);
    std::remove(s.temporary.c_str());
  }
  if (series_ && series_->tracked) {
    remove_series_folder(*series_->tracked); // by names built in its own buffer: no allocation here
    series_->tracked->live.store(false);
  }
}

void OutputTransaction::commit() {
  for (const Staged& s : staged_) sync_file(s.option, s.path, s.temporary); // a series' files were synced when closed
  // Renamed in order: a series' members, the staged files, the series' index last (a reader that
  // finds the index finds every file it names). A failure undoes the renames already done.
  std::size_t members_done = 0, staged_done = 0;
  const auto fail = [&](const std::string& option, const std::string& path) {
    const std::string reason = std::strerror(errno);
    for (std::size_t k = 0; k < members_done; ++k) std::remove(series_->members.path(k).c_str());
    for (std::size_t k = 0; k < staged_done; ++k) std::remove(staged_[k].path.c_str());
    return InputError(option, "cannot write \"" + path + "\": " + reason);
  };
  if (series_) {
    const std::size_t created = series_->tracked->created.load();
    for (; members_done < created; ++members_done) {
      const std::string temporary = series_->folder + "/" + series_->members.name(members_done);
      const std::string path = series_->members.path(members_done);
      if (std::rename(temporary.c_str(), path.c_str()) != 0) throw fail(series_->option, path);
    }
  }
  for (; staged_done < staged_.size(); ++staged_done) {
    const Staged& s = staged_[staged_done];
    untrack(s.tracked); // renamed or removed below: either way no longer ours to clean up
    if (std::rename(s.temporary.c_str(), s.path.c_str()) != 0) throw fail(s.option, s.path);
  }
  if (series_) {
    const std::string temporary =
        series_->folder + "/" + std::filesystem::path(series_->index_path).filename().string();
    if (std::rename(temporary.c_str(), series_->index_path.c_str()) != 0) throw fail(series_->option, series_->index_path);
    series_->tracked->live.store(false);
    ::rmdir(series_->folder.c_str()); // empty now
    series_.reset();
  }
  staged_.clear();
}

void OutputTransaction::stage_series(const std::string& option, const std::string& index_path, const FrameNames& members) {
  require_not_an_input(option, index_path);
  const std::filesystem::path p(index_path);
  const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  std::random_device rd;
  static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  std::string folder;
  for (int attempt = 0; attempt < 100 && folder.empty(); ++attempt) {
    std::string tag;
    for (int k = 0; k < 8; ++k) tag += digits[rd() % 36];
    std::string hidden = ".";
    hidden += p.filename().string();
    const std::string name = (dir / (hidden + "." + tag + ".tmp")).string();
    if (::mkdir(name.c_str(), 0700) == 0) folder = name;
    else if (errno != EEXIST)
      throw InputError(option, "cannot write \"" + index_path + "\": " + std::strerror(errno));
  }
  if (folder.empty())
    throw InputError(option, "cannot write \"" + index_path + "\": no free temporary name");
  const std::string index = p.filename().string();
  const std::size_t longest = std::max(members.prefix.size() + std::max<std::size_t>(members.digits, 20) +
                                           members.suffix.size(),
                                       index.size());
  auto* node = new TrackedSeries{copy_text(folder),
                                 new char[folder.size() + 1 + longest + 1],
                                 copy_text(members.prefix),
                                 copy_text(members.suffix),
                                 copy_text(index),
                                 members.digits,
                                 {0},
                                 {true},
                                 g_series.load()};
  g_series.store(node);
  series_ = Series{option, index_path, members, folder, node};
}

namespace {
/// Creates the new, empty file `name` (O_EXCL, O_NOFOLLOW) for the output `path`.
void create_exclusive(const std::string& option, const std::string& path, const std::string& name) {
  const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0) throw InputError(option, "cannot write \"" + path + "\": " + std::strerror(errno));
  ::close(fd);
}
} // namespace

Writer OutputTransaction::open_series_member(std::size_t k) {
  Series& s = *series_;
  // Counted before the file exists, so an interrupt never misses one.
  if (s.tracked->created.load() < k + 1) s.tracked->created.store(k + 1);
  const std::string temporary = s.folder + "/" + s.members.name(k);
  const std::string path = s.members.path(k);
  create_exclusive(s.option, path, temporary);
  Writer w(s.option, path, temporary);
  w.sync_on_close();
  return w;
}

Writer OutputTransaction::open_series_index() {
  Series& s = *series_;
  const std::string temporary = s.folder + "/" + std::filesystem::path(s.index_path).filename().string();
  create_exclusive(s.option, s.index_path, temporary);
  Writer w(s.option, s.index_path, temporary);
  w.sync_on_close();
  return w;
}

// ---------------------------------------------------------------------------------------------
// Values

ordered_json scene_value(const Scene& scene) { return ordered_json::parse(scene_to_json(scene)); }

std::string content_hash(std::string_view text) {
  std::uint64_t h = 14695981039346656037ull; // FNV-1a offset basis and prime (64 bits)
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::string("fnv1a64:") + hex;
}

namespace {
/// `target` relative to the folder of `from_file` when both are relative or both absolute (so a
/// result and its scene can move together); otherwise `target` as it is.
std::string path_relative_to_file(const std::string& target, const std::string& from_file) {
  namespace fs = std::filesystem;
  const fs::path t(target), from(from_file);
  std::error_code ec;
  const fs::path base = fs::absolute(from, ec).parent_path();
  if (ec) return target;
  const fs::path absolute_target = fs::absolute(t, ec);
  if (ec) return target;
  const fs::path rel = absolute_target.lexically_normal().lexically_relative(base.lexically_normal());
  if (rel.empty()) return target;
  return t.is_absolute() ? absolute_target.lexically_normal().string() : rel.string();
}
} // namespace

void write_scene_members(JsonObjectWriter& o, const Scene& scene, const SceneSource& source, const std::string& output) {
  if (source.embed || source.path == "default") {
    io::write_embedded_scene(o, scene);
    return;
  }
  o.member("scene_file", path_relative_to_file(source.path, output));
  o.member("scene_file_size", source.scene_size);
  o.member("scene_file_hash", source.scene_hash);
  if (!scene.mesh_file.empty()) {
    o.member("mesh_file_size", source.mesh_size);
    o.member("mesh_file_hash", source.mesh_hash);
  }
}

SceneSource stamp_scene_files(const Scene& scene, const std::string& path, bool embed) {
  SceneSource source;
  source.path = path;
  source.embed = embed;
  if (embed || path == "default") return source;
  const std::string text = read_text_file(path);
  source.scene_size = text.size();
  source.scene_hash = content_hash(text);
  if (!scene.mesh_file.empty()) {
    const std::string mesh = read_text_file(scene.mesh_file);
    source.mesh_size = mesh.size();
    source.mesh_hash = content_hash(mesh);
  }
  return source;
}

bool all_finite(const Eigen::VectorXd& v) { return v.allFinite(); }

// ---------------------------------------------------------------------------------------------
// Reading results back

namespace {

/// The problem part of an InputError's message ("path: problem").
std::string problem_of(const InputError& e) {
  const std::string what = e.what();
  const std::string prefix = e.path + ": ";
  return what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
}

Scene embedded_scene(const json& j, const std::string& pointer) {
  if (!j.contains("scene")) throw InputError(pointer.empty() ? "/" : pointer, "missing key \"scene\"");
  try {
    return parse_scene(j.at("scene").dump());
  } catch (const InputError& e) {
    const std::string inner = e.path == "/" || e.path.empty() ? "" : e.path;
    throw InputError("/scene" + inner, problem_of(e));
  }
}

/// Checks that the file at `path` still has the size and hash a result recorded at
/// /<size_key> and /<hash_key>; returns its text. `what` names the file in messages.
std::string check_unchanged(const json& j, const std::string& size_key, const std::string& hash_key,
                            const std::string& path, const std::string& what) {
  std::string text;
  try {
    text = read_text_file(path);
  } catch (const InputError& e) {
    throw InputError("/scene_file", what + " \"" + path + "\" that this result refers to cannot be read (" +
                                        problem_of(e) + "); results written with --embed-scene carry their scene");
  }
  for (const std::string& key : {size_key, hash_key})
    if (!j.contains(key)) throw InputError("/" + key, "missing (a result that refers to its scene file records its size and hash)");
  const json& size = j.at(size_key);
  const json& hash = j.at(hash_key);
  if (!size.is_number_unsigned()) throw InputError("/" + size_key, "expected a file size in bytes");
  if (!hash.is_string()) throw InputError("/" + hash_key, "expected a string \"fnv1a64:…\"");
  if (size.get<std::uint64_t>() != text.size() || hash.get<std::string>() != content_hash(text))
    throw InputError("/" + hash_key, what + " \"" + path + "\" has changed since this result was written (" +
                                         std::to_string(text.size()) + " bytes, " + content_hash(text) +
                                         "; the result recorded " + size.dump() + " bytes, " + hash.dump() +
                                         "): solve again, or write results with --embed-scene");
  return text;
}

/// The scene a result refers to by "scene_file" (relative to the result's folder), checked
/// against the size and hash the result recorded, and the same for the mesh file it reads.
Scene referenced_scene(const json& j, const std::string& result_path) {
  const json& file = j.at("scene_file");
  if (!file.is_string() || file.get<std::string>().empty()) throw InputError("/scene_file", "expected a file path");
  std::filesystem::path p(file.get<std::string>());
  if (p.is_relative()) p = std::filesystem::path(result_path).parent_path() / p;
  const std::string path = p.lexically_normal().string();
  check_unchanged(j, "scene_file_size", "scene_file_hash", path, "the scene file");
  Scene scene = load_scene_file(path);
  if (j.contains("mesh_file_hash") || !scene.mesh_file.empty()) {
    if (scene.mesh_file.empty() || !j.contains("mesh_file_hash"))
      throw InputError("/scene_file", "the scene file \"" + path + "\" and this result disagree about a mesh file");
    check_unchanged(j, "mesh_file_size", "mesh_file_hash", scene.mesh_file, "the mesh file");
  }
  return scene;
}

Eigen::VectorXd read_positions(const json& a, const std::string& pointer, int num_nodes) {
  if (!a.is_array()) throw InputError(pointer, "expected an array of [x, y] pairs");
  if (static_cast<int>(a.size()) != num_nodes)
    throw InputError(pointer, "expected " + std::to_string(num_nodes) + " positions (one per node), got " +
                                  std::to_string(a.size()));
  Eigen::VectorXd x(2 * num_nodes);
  for (int i = 0; i < num_nodes; ++i) {
    const json& p = a[static_cast<std::size_t>(i)];
    const std::string here = pointer + "/" + std::to_string(i);
    if (!p.is_array() || p.size() != 2) throw InputError(here, "expected an [x, y] pair");
    for (int k = 0; k < 2; ++k) {
      const json& v = p[static_cast<std::size_t>(k)];
      if (!v.is_number()) throw InputError(here + "/" + std::to_string(k), "expected a number");
      const double d = v.get<double>();
      if (!std::isfinite(d)) throw InputError(here + "/" + std::to_string(k), "not finite");
      x[2 * i + k] = d;
    }
  }
  return x;
}

Eigen::VectorXd read_control(const json& j, const std::string& pointer, const Scene& scene) {
  if (!j.contains("control")) return scene.control;
  const json& a = j.at("control");
  const std::string here = pointer + "/control";
  if (!a.is_array()) throw InputError(here, "expected an array of numbers");
  const int expected = make_control_layout(scene).size();
  if (static_cast<int>(a.size()) != expected)
    throw InputError(here, "expected " + std::to_string(expected) + " values (" + control_length_text(scene) +
                               "), got " + std::to_string(a.size()));
  Eigen::VectorXd u(expected);
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a[i].is_number()) throw InputError(here + "/" + std::to_string(i), "expected a number");
    u[static_cast<Eigen::Index>(i)] = a[i].get<double>();
    if (!std::isfinite(u[static_cast<Eigen::Index>(i)]))
      throw InputError(here + "/" + std::to_string(i), "not finite");
  }
  return u;
}

} // namespace

Scene load_scene_file(const std::string& path_or_default) {
  SceneLoadTimings timings;
  return load_scene_file(path_or_default, timings);
}

Scene load_scene_file(const std::string& path_or_default, SceneLoadTimings& timings) {
  note_input(path_or_default);
  Scene scene;
  try {
    scene = load_scene(path_or_default, timings);
  } catch (const InputError& e) {
    if (!e.path.empty()) throw;
    throw InputError(path_or_default, problem_of(e));
  }
  note_input(scene.mesh_file); // never overwritten by an output of this run
  for (const std::string& w : scene.warnings) std::cerr << "softmanip: warning: " << w << '\n';
  return scene;
}

LoadedState load_scene_or_result(const std::string& path) {
  LoadedState s;
  if (path == "default") {
    s.scene = load_scene_file(path);
    s.u = s.scene.control;
    s.kind = "scene";
    return s;
  }
  const std::string text = read_text_file(path); // the wording of every input file
  detail::JsonTree<json> tree; // freed without allocating, also when memory runs out (json_tree.hpp)
  detail::JsonSyntaxError syntax;
  detail::parse_json_tree(text, tree, syntax); // not JSON: load_scene_file below reports where
  const json& j = tree.value;
  const bool is_result = j.is_object() && j.contains("positions");
  const bool is_frames = j.is_object() && !is_result && j.contains("frames");
  if (!is_result && !is_frames) {
    // A scene file: the library parses it (and reports malformed JSON with its location).
    s.scene = load_scene_file(path);
    s.u = s.scene.control;
    s.kind = "scene";
    return s;
  }
  s.scene = j.contains("scene") || !j.contains("scene_file") ? embedded_scene(j, "") : referenced_scene(j, path);
  const int n = s.scene.mesh.num_nodes();
  if (is_result) {
    s.x = read_positions(j.at("positions"), "/positions", n);
    s.kind = "result";
  } else {
    const json& frames = j.at("frames");
    if (!frames.is_array() || frames.empty()) throw InputError("/frames", "expected a non-empty array of frames");
    const std::size_t last = frames.size() - 1;
    const std::string here = "/frames/" + std::to_string(last);
    if (!frames[last].is_object() || !frames[last].contains("positions"))
      throw InputError(here, "missing key \"positions\"");
    s.x = read_positions(frames[last].at("positions"), here + "/positions", n);
    s.kind = "frames";
  }
  s.u = read_control(j, "", s.scene);
  return s;
}

} // namespace softmanip::cli
