#include "endoservo/dicom/cine_reader.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <gdcmByteValue.h>
#include <gdcmFileMetaInformation.h>
#include <gdcmReader.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>

#include "tags.hpp"

namespace fs = std::filesystem;

namespace endoservo::dicom {

namespace {

constexpr const char* kImplicitLittleEndian = "1.2.840.10008.1.2";
constexpr const char* kExplicitLittleEndian = "1.2.840.10008.1.2.1";
// Rows and columns of a pixel may differ by this share before one number can no longer stand
// for both (1 %: a rounding in the exporter, not an anisotropic detector).
constexpr double kSquarePixelTolerance = 0.01;

using tags::TagReader;

std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", x);
  return text;
}

void checkTransferSyntax(const std::string& uid, const std::string& file) {
  if (uid == kImplicitLittleEndian || uid == kExplicitLittleEndian) return;
  const gdcm::TransferSyntax ts(gdcm::TransferSyntax::GetTSType(uid.c_str()));
  const std::string advice =
      ": export the run uncompressed (explicit VR little endian, 1.2.840.10008.1.2.1)";
  if (ts.IsValid() && ts.IsEncapsulated()) {
    throw UnsupportedTransferSyntax(
        file, "compressed (encapsulated) transfer syntax " + uid + " is not supported" + advice);
  }
  throw UnsupportedTransferSyntax(
      file, "transfer syntax " + uid +
                " is not supported (only implicit and explicit VR little endian are)" + advice);
}

std::string transferSyntaxOf(const gdcm::File& dicom_file, const std::string& file) {
  const TagReader meta(dicom_file.GetHeader(), file);
  if (auto uid = meta.text(tags::kTransferSyntaxUid)) return *uid;
  // No file meta information: GDCM guessed the encoding from the data set itself.
  const char* guessed = dicom_file.GetHeader().GetDataSetTransferSyntax().GetString();
  if (guessed == nullptr) throw NotDicom(file, "no TransferSyntaxUID (0002,0010) and no recognisable encoding");
  return guessed;
}

void checkModality(const TagReader& tags, CineInfo& info) {
  const auto modality = tags.text(tags::kModality);
  if (!modality) tags.missing(tags::kModality, "a cine run must be XA or RF");
  if (*modality != "XA" && *modality != "RF") {
    throw WrongModality(tags.file(), "modality is " + *modality +
                                         ", expected XA (X-ray angiography) or RF (radio fluoroscopy)");
  }
  info.modality = *modality;
}

void readPixelFormat(const TagReader& tags, CineInfo& info) {
  const uint16_t samples = tags.requiredUnsignedShort(tags::kSamplesPerPixel);
  if (samples != 1) tags.invalid(tags::kSamplesPerPixel, "is " + std::to_string(samples) + ", expected 1 (grey)");
  const auto photometric = tags.text(tags::kPhotometric);
  if (!photometric) tags.missing(tags::kPhotometric, "needed to read the pixels");
  if (*photometric != "MONOCHROME1" && *photometric != "MONOCHROME2") {
    tags.invalid(tags::kPhotometric, "is " + *photometric + ", expected MONOCHROME1 or MONOCHROME2");
  }
  info.photometric = *photometric;
  info.rows = tags.requiredUnsignedShort(tags::kRows);
  info.columns = tags.requiredUnsignedShort(tags::kColumns);
  if (info.rows == 0) tags.invalid(tags::kRows, "is 0");
  if (info.columns == 0) tags.invalid(tags::kColumns, "is 0");
  info.bits_allocated = tags.requiredUnsignedShort(tags::kBitsAllocated);
  if (info.bits_allocated != 8 && info.bits_allocated != 16) {
    tags.invalid(tags::kBitsAllocated, "is " + std::to_string(info.bits_allocated) + ", expected 8 or 16");
  }
  info.bits_stored = tags.requiredUnsignedShort(tags::kBitsStored);
  if (info.bits_stored < 1 || info.bits_stored > info.bits_allocated) {
    tags.invalid(tags::kBitsStored, "is " + std::to_string(info.bits_stored) + ", expected 1.." +
                                        std::to_string(info.bits_allocated));
  }
  const uint16_t representation = tags.requiredUnsignedShort(tags::kPixelRepresentation);
  if (representation > 1) tags.invalid(tags::kPixelRepresentation, "is " + std::to_string(representation) + ", expected 0 or 1");
  info.signed_pixels = representation == 1;
}

void readFrameCount(const TagReader& tags, CineInfo& info) {
  const auto frames = tags.number(tags::kNumberOfFrames);
  if (!frames) {
    info.frame_count = 1;  // a single-frame image has no NumberOfFrames
    return;
  }
  if (*frames < 1 || *frames > 1e6 || std::floor(*frames) != *frames) {
    tags.invalid(tags::kNumberOfFrames, "is " + number(*frames) + ", expected a whole number >= 1");
  }
  info.frame_count = static_cast<int>(*frames);
}

// Copies the pixel data after checking its length against the frames the header announces.
std::vector<uint8_t> readPixelData(const gdcm::DataSet& data_set, const TagReader& tags,
                                   const CineInfo& info) {
  if (!data_set.FindDataElement(tags::kPixelData.tag())) tags.missing(tags::kPixelData, "the file holds no image");
  const gdcm::DataElement& element = data_set.GetDataElement(tags::kPixelData.tag());
  const gdcm::ByteValue* bytes = element.GetByteValue();
  if (bytes == nullptr) {
    throw UnsupportedTransferSyntax(tags.file(), "pixel data is encapsulated (compressed fragments), not supported");
  }
  const size_t frame_bytes = static_cast<size_t>(info.rows) * info.columns * (info.bits_allocated / 8);
  const size_t needed = frame_bytes * static_cast<size_t>(info.frame_count);
  const size_t held = bytes->GetLength();
  // DICOM pads a value to an even length: one byte more than the frames need is padding.
  if (held < needed || held > needed + 1 || bytes->GetPointer() == nullptr) {
    throw FrameCountMismatch(
        tags.file(), "NumberOfFrames (0028,0008) is " + std::to_string(info.frame_count) + " frames of " +
                         std::to_string(info.columns) + "x" + std::to_string(info.rows) + " at " +
                         std::to_string(info.bits_allocated) + " bits (" + std::to_string(needed) +
                         " bytes), but PixelData (7FE0,0010) holds " + std::to_string(held) + " bytes (" +
                         number(static_cast<double>(held) / static_cast<double>(frame_bytes)) + " frames)");
  }
  const auto* p = reinterpret_cast<const uint8_t*>(bytes->GetPointer());
  return std::vector<uint8_t>(p, p + needed);
}

void readFrameTime(const TagReader& tags, CineInfo& info) {
  if (auto ms = tags.number(tags::kFrameTime)) {
    if (!(*ms > 0.0)) tags.invalid(tags::kFrameTime, "is " + number(*ms) + " ms, expected > 0");
    info.frame_time_ms = *ms;
    info.frame_time_source = tags::kFrameTime.text();
    return;
  }
  const std::vector<double> vector_ms = tags.numbers(tags::kFrameTimeVector);
  if (vector_ms.size() >= 2) {
    // Entry i is the time from frame i-1 to frame i; the first entry is 0.
    double sum = 0.0;
    for (size_t i = 1; i < vector_ms.size(); ++i) sum += vector_ms[i];
    const double mean = sum / static_cast<double>(vector_ms.size() - 1);
    if (!(mean > 0.0)) tags.invalid(tags::kFrameTimeVector, "has a mean increment of " + number(mean) + " ms, expected > 0");
    info.frame_time_ms = mean;
    info.frame_time_source = tags::kFrameTimeVector.text() + " (mean increment)";
    return;
  }
  for (const tags::Named* rate_tag : {&tags::kCineRate, &tags::kRecommendedDisplayFrameRate}) {
    if (auto fps = tags.number(*rate_tag)) {
      if (!(*fps > 0.0)) tags.invalid(*rate_tag, "is " + number(*fps) + " frames/s, expected > 0");
      info.frame_time_ms = 1000.0 / *fps;
      info.frame_time_source = rate_tag->text();
      return;
    }
  }
}

// A spacing tag's one number for both axes, or nullopt with the reason in `why`.
std::optional<double> squareSpacing(const TagReader& tags, const tags::Named& tag, std::string& why) {
  const std::vector<double> values = tags.numbers(tag);
  if (values.empty()) return std::nullopt;
  if (values.size() != 2) tags.invalid(tag, "has " + std::to_string(values.size()) + " values, expected 2 (row\\column)");
  if (!(values[0] > 0.0) || !(values[1] > 0.0)) {
    tags.invalid(tag, "is " + number(values[0]) + "\\" + number(values[1]) + " mm, expected > 0");
  }
  if (std::abs(values[0] - values[1]) > kSquarePixelTolerance * std::max(values[0], values[1])) {
    why = tag.text() + " " + number(values[0]) + "\\" + number(values[1]) +
          " mm: pixels not square, spacing unknown";
    return std::nullopt;
  }
  return 0.5 * (values[0] + values[1]);
}

void readPixelSpacing(const TagReader& tags, CineInfo& info) {
  std::string why = "no " + tags::kImagerPixelSpacing.text() + " nor " + tags::kPixelSpacing.text();
  if (auto imager = squareSpacing(tags, tags::kImagerPixelSpacing, why)) {
    const std::string base = tags::kImagerPixelSpacing.text() + " " + number(*imager) + " mm";
    if (auto factor = tags.number(tags::kMagnificationFactor)) {
      if (!(*factor >= 1.0)) tags.invalid(tags::kMagnificationFactor, "is " + number(*factor) + ", expected >= 1");
      info.pixel_spacing_mm = *imager / *factor;
      info.spacing_source = SpacingSource::kImagerCorrectedByFactor;
      info.spacing_text = base + " / " + tags::kMagnificationFactor.text() + " " + number(*factor);
      return;
    }
    const auto sid = tags.number(tags::kDistanceSourceToDetector);
    const auto sod = tags.number(tags::kDistanceSourceToPatient);
    if (sid && sod) {
      if (!(*sod > 0.0) || !(*sid >= *sod)) {
        tags.invalid(tags::kDistanceSourceToPatient, "is " + number(*sod) + " mm with " +
                                                         tags::kDistanceSourceToDetector.text() + " " +
                                                         number(*sid) + " mm: expected 0 < it <= that");
      }
      info.pixel_spacing_mm = *imager * *sod / *sid;
      info.spacing_source = SpacingSource::kImagerCorrectedByDistances;
      info.spacing_text = base + " * " + tags::kDistanceSourceToPatient.text() + " " + number(*sod) +
                          " / " + tags::kDistanceSourceToDetector.text() + " " + number(*sid);
      return;
    }
    info.pixel_spacing_mm = *imager;
    info.spacing_source = SpacingSource::kImagerUncorrected;
    info.spacing_text = base + " (at the detector: no magnification tags)";
    return;
  }
  if (!tags.numbers(tags::kImagerPixelSpacing).empty()) {  // present, but not square
    info.spacing_text = why;
    return;
  }
  if (auto spacing = squareSpacing(tags, tags::kPixelSpacing, why)) {
    info.pixel_spacing_mm = *spacing;
    info.spacing_source = SpacingSource::kPixelSpacing;
    info.spacing_text = tags::kPixelSpacing.text() + " " + number(*spacing) + " mm";
    return;
  }
  info.spacing_text = why;
}

// The stored word's value after masking to BitsStored, sign extension and the modality rescale.
double rescaledValue(uint32_t word, const CineInfo& info, double slope, double intercept) {
  const uint32_t mask = (1u << info.bits_stored) - 1u;
  int64_t stored = word & mask;
  if (info.signed_pixels && (stored & (int64_t{1} << (info.bits_stored - 1))) != 0) {
    stored -= int64_t{1} << info.bits_stored;
  }
  return static_cast<double>(stored) * slope + intercept;
}

// Which stored words occur in the run (one flag per possible word).
std::vector<bool> wordsPresent(const std::vector<uint8_t>& pixels, int bits_allocated) {
  std::vector<bool> present(size_t{1} << bits_allocated, false);
  if (bits_allocated == 8) {
    for (uint8_t v : pixels) present[v] = true;
  } else {
    for (size_t i = 0; i + 1 < pixels.size(); i += 2) present[pixels[i] | (pixels[i + 1] << 8)] = true;
  }
  return present;
}

// The grey look-up table: every possible stored word -> 0..255, as the header describes.
std::vector<uint8_t> greyLut(const TagReader& tags, const std::vector<uint8_t>& pixels, CineInfo& info) {
  const double slope = tags.number(tags::kRescaleSlope).value_or(1.0);
  const double intercept = tags.number(tags::kRescaleIntercept).value_or(0.0);
  if (slope == 0.0) tags.invalid(tags::kRescaleSlope, "is 0");
  const auto centre = tags.number(tags::kWindowCenter);
  const auto width = tags.number(tags::kWindowWidth);
  const size_t words = size_t{1} << info.bits_allocated;
  std::vector<double> value(words);
  for (size_t w = 0; w < words; ++w) value[w] = rescaledValue(static_cast<uint32_t>(w), info, slope, intercept);
  std::vector<uint8_t> lut(words);
  const bool invert = info.photometric == "MONOCHROME1";
  auto put = [&](size_t w, double grey) {
    const double g = std::clamp(grey, 0.0, 255.0);
    lut[w] = static_cast<uint8_t>(std::lround(invert ? 255.0 - g : g));
  };
  if (centre && width) {
    if (!(*width >= 1.0)) tags.invalid(tags::kWindowWidth, "is " + number(*width) + ", expected >= 1");
    // PS3.3 C.11.2.1.2.1: linear VOI function.
    for (size_t w = 0; w < words; ++w) {
      const double x = value[w];
      const double lo = *centre - 0.5 - (*width - 1.0) / 2.0;
      const double hi = *centre - 0.5 + (*width - 1.0) / 2.0;
      put(w, x <= lo ? 0.0 : x > hi ? 255.0 : ((x - (*centre - 0.5)) / (*width - 1.0) + 0.5) * 255.0);
    }
    info.grey_mapping = "WindowCenter " + number(*centre) + " / WindowWidth " + number(*width) +
                        " (DICOM linear VOI) after rescale * " + number(slope) + " + " + number(intercept);
  } else if (info.bits_allocated == 8 && info.bits_stored == 8 && !info.signed_pixels && slope == 1.0 &&
             intercept == 0.0) {
    for (size_t w = 0; w < words; ++w) put(w, static_cast<double>(w));
    info.grey_mapping = "8-bit values as stored (no window, no rescale)";
  } else {
    const std::vector<bool> present = wordsPresent(pixels, info.bits_allocated);
    double low = 0.0, high = 0.0;
    bool any = false;
    for (size_t w = 0; w < words; ++w) {
      if (!present[w]) continue;
      low = any ? std::min(low, value[w]) : value[w];
      high = any ? std::max(high, value[w]) : value[w];
      any = true;
    }
    const double span = high > low ? high - low : 1.0;
    for (size_t w = 0; w < words; ++w) put(w, (value[w] - low) / span * 255.0);
    info.grey_mapping = "the run's range " + number(low) + ".." + number(high) +
                        " onto 0..255 (no window) after rescale * " + number(slope) + " + " + number(intercept);
  }
  return lut;
}

// GDCM's warnings go to one process-wide stream; the reader takes it over while it reads a file,
// both to keep GDCM's text off stderr and to learn of a file cut short inside its pixel data,
// which GDCM reads as far as it goes, reports only as a warning and pads.
class GdcmWarnings {
 public:
  GdcmWarnings() : lock_(mutex()), previous_(gdcm::Trace::GetWarningStream()) {
    gdcm::Trace::SetWarningStream(captured_);
  }
  ~GdcmWarnings() { gdcm::Trace::SetWarningStream(previous_); }
  bool mention(const std::string& text) const { return captured_.str().find(text) != std::string::npos; }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  std::ostream& previous_;
  std::ostringstream captured_;
};

// Declared by the sanitizers' runtime when one is linked in; null otherwise.
extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));

// Address space the child may add to what it has while it parses: three copies of the file
// (GDCM's data set, the pixel data copied out, slack) and 256 MiB for GDCM itself. A length
// field that promises gigabytes in a small file then fails at once instead of being
// allocated and zeroed.
uint64_t parseBudgetBytes(const fs::path& file) {
  std::error_code ec;
  const uint64_t size = fs::file_size(file, ec);
  return 3 * (ec ? 0 : size) + (uint64_t{256} << 20);
}

// The child's own address space now, bytes (/proc/self/statm's first field, in pages).
uint64_t addressSpaceBytes() {
  std::ifstream statm("/proc/self/statm");
  uint64_t pages = 0;
  statm >> pages;
  return pages * static_cast<uint64_t>(::sysconf(_SC_PAGESIZE));
}

[[noreturn]] void parseInChild(const fs::path& file, uint64_t budget_bytes) {
  // The child's death is the answer, not a finding: default actions for the fatal signals, and
  // in a sanitizer build (tests, fuzzing) no death callback of the parent's (libFuzzer's would
  // write the child's end as a crash of its own).
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
  if (__sanitizer_set_death_callback != nullptr) __sanitizer_set_death_callback(nullptr);
  const int null_fd = ::open("/dev/null", O_WRONLY);
  if (null_fd >= 0) ::dup2(null_fd, STDERR_FILENO);
  const rlim_t limit = addressSpaceBytes() + budget_bytes;
  const struct rlimit address_space = {limit, limit};
  ::setrlimit(RLIMIT_AS, &address_space);
  gdcm::Trace::WarningOff();
  gdcm::Trace::ErrorOff();
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  bool read = false;
  try {
    read = reader.Read();
  } catch (...) {  // std::bad_alloc past the budget, or GDCM's own exceptions
  }
  ::_exit(read ? 0 : 1);
}

// Debian builds GDCM with its assertions on, and some malformed files make its parser abort
// the process (an assertion on the stream's state) or allocate what a length field promises
// (gigabytes, in a file of a few hundred bytes). So the file is parsed first in a child
// process with a bounded address space: only a file GDCM parses there is parsed here. The
// child writes nothing (its stderr, where GDCM writes, goes to /dev/null) and reports by its
// exit status.
void checkGdcmParses(const fs::path& file) {
  const uint64_t budget = parseBudgetBytes(file);
  const pid_t pid = ::fork();
  if (pid < 0) throw NotDicom(file.string(), std::string("cannot fork to parse it: ") + std::strerror(errno));
  if (pid == 0) parseInChild(file, budget);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status)) {
    throw NotDicom(file.string(), "malformed: GDCM's parser aborts on it (signal " +
                                      std::to_string(WTERMSIG(status)) + ")");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw NotDicom(file.string(), "not a DICOM file, or malformed or cut short before its data set ends (GDCM "
                                  "cannot parse it within " + std::to_string(budget >> 20) + " MiB)");
  }
}

// Reads the file's data set; GDCM reports a file it cannot parse by returning false (or, for
// some malformed files, by throwing).
void readDataSet(gdcm::Reader& reader, const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw NotDicom(file.string(), "no such file");
  checkGdcmParses(file);
  reader.SetFileName(file.c_str());
  bool read = false;
  GdcmWarnings warnings;
  try {
    read = reader.Read();
  } catch (const std::exception& e) {
    throw NotDicom(file.string(), std::string("not a readable DICOM file: ") + e.what());
  }
  if (!read) throw NotDicom(file.string(), "not a DICOM file, or cut short before its data set ends");
  if (warnings.mention("Incomplete Pixel Data")) {
    throw FrameCountMismatch(file.string(), "cut short: PixelData (7FE0,0010) ends before the length its header gives");
  }
}

}  // namespace

CineReader::CineReader(const fs::path& file) {
  info_.file = file.string();
  gdcm::Reader reader;
  readDataSet(reader, file);
  const gdcm::DataSet& data_set = reader.GetFile().GetDataSet();
  const TagReader tags(data_set, info_.file);
  info_.transfer_syntax_uid = transferSyntaxOf(reader.GetFile(), info_.file);
  checkTransferSyntax(info_.transfer_syntax_uid, info_.file);
  checkModality(tags, info_);
  readPixelFormat(tags, info_);
  readFrameCount(tags, info_);
  pixel_data_ = readPixelData(data_set, tags, info_);
  readFrameTime(tags, info_);
  readPixelSpacing(tags, info_);
  grey_lut_ = greyLut(tags, pixel_data_, info_);
}

CineReader::~CineReader() = default;

cv::Mat CineReader::frame(int index) const {
  if (index < 0 || index >= info_.frame_count) {
    throw std::out_of_range("dicom: " + info_.file + ": frame " + std::to_string(index) + " of " +
                            std::to_string(info_.frame_count));
  }
  cv::Mat grey(info_.rows, info_.columns, CV_8UC1);
  const size_t pixels = static_cast<size_t>(info_.rows) * info_.columns;
  uint8_t* out = grey.ptr<uint8_t>();
  if (info_.bits_allocated == 8) {
    const uint8_t* in = pixel_data_.data() + pixels * static_cast<size_t>(index);
    for (size_t i = 0; i < pixels; ++i) out[i] = grey_lut_[in[i]];
  } else {
    const uint8_t* in = pixel_data_.data() + 2 * pixels * static_cast<size_t>(index);
    for (size_t i = 0; i < pixels; ++i) out[i] = grey_lut_[in[2 * i] | (in[2 * i + 1] << 8)];
  }
  return grey;
}

std::string describe(SpacingSource source) {
  switch (source) {
    case SpacingSource::kNone: return "unknown";
    case SpacingSource::kImagerCorrectedByFactor: return "ImagerPixelSpacing / EstimatedRadiographicMagnificationFactor";
    case SpacingSource::kImagerCorrectedByDistances: return "ImagerPixelSpacing * DistanceSourceToPatient / DistanceSourceToDetector";
    case SpacingSource::kImagerUncorrected: return "ImagerPixelSpacing (uncorrected)";
    case SpacingSource::kPixelSpacing: return "PixelSpacing";
  }
  return "unknown";
}

bool looksLikeDicom(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char head[132] = {};
  if (!in.read(head, sizeof head)) return false;
  return std::memcmp(head + 128, "DICM", 4) == 0;
}

}  // namespace endoservo::dicom
