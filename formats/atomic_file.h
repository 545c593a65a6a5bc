// Atomic file output: write to a temporary file beside the target, then rename over it, so a
// reader never sees a half-written file and a failed run leaves the old file untouched.
#ifndef TRAJCAST_FORMATS_ATOMIC_FILE_H_
#define TRAJCAST_FORMATS_ATOMIC_FILE_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace trajcast::formats {

// Writes bytes to path atomically. Throws std::runtime_error naming the path on failure.
void WriteFileAtomically(const std::string& path, std::string_view bytes);
inline void WriteFileAtomically(const std::string& path, const std::vector<uint8_t>& bytes) {
  WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// For writers that need a path of their own (cv::imwrite, cv::VideoWriter): Commit() renames the
// temporary onto the target; the destructor removes the temporary if Commit() was not reached.
// The temporary keeps the target's extension, since some writers pick the format from it.
class PendingFile {
 public:
  explicit PendingFile(std::string target);
  ~PendingFile();
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;

  const std::string& temp_path() const { return temp_; }
  const std::string& target_path() const { return target_; }
  void Commit();  // throws std::runtime_error naming the target on failure

 private:
  std::string target_;
  std::string temp_;
  bool committed_ = false;
};

// Removes the temporaries that writers killed before Commit() (SIGKILL, power loss) left in dir:
// files named ".name.tmp-PID-N.ext" whose PID is no longer a running process. Returns how many.
// Files of a live writer, and every other file, are left alone.
size_t RemoveStaleTemporaries(const std::string& dir);

// Reads a whole file; throws std::runtime_error naming the path if it cannot.
std::vector<uint8_t> ReadFileBytes(const std::string& path);

// Creates a directory (and parents) or throws naming it; fine if it exists.
void EnsureDirectory(const std::string& path);

}  // namespace trajcast::formats

#endif  // TRAJCAST_FORMATS_ATOMIC_FILE_H_
