#include "dicom_test_files.hpp"

#include <stdexcept>

#include <gdcmAttribute.h>
#include <gdcmDataElement.h>
#include <gdcmDataSet.h>
#include <gdcmFileMetaInformation.h>
#include <gdcmFragment.h>
#include <gdcmSequenceOfFragments.h>
#include <gdcmTransferSyntax.h>
#include <gdcmWriter.h>
#include <opencv2/imgproc.hpp>

namespace endoservo::dicom::testing {

namespace {

void putText(gdcm::DataSet& ds, uint16_t group, uint16_t element, const char* vr, std::string value) {
  if (value.size() % 2 == 1) value += (std::string(vr) == "UI") ? '\0' : ' ';
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(gdcm::VR::GetVRType(vr));
  de.SetByteValue(value.data(), static_cast<uint32_t>(value.size()));
  ds.Replace(de);
}

void putUs(gdcm::DataSet& ds, uint16_t group, uint16_t element, uint16_t value) {
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(gdcm::VR::US);
  const char bytes[2] = {static_cast<char>(value & 0xff), static_cast<char>(value >> 8)};
  de.SetByteValue(bytes, 2);
  ds.Replace(de);
}

std::vector<char> pixelBytes(const CineFile& cine) {
  std::vector<char> bytes;
  for (const cv::Mat& f : cine.frames) {
    const cv::Mat c = f.isContinuous() ? f : f.clone();
    const auto* p = reinterpret_cast<const char*>(c.data);
    bytes.insert(bytes.end(), p, p + c.total() * c.elemSize());  // little-endian host
  }
  if (bytes.size() % 2 == 1) bytes.push_back(0);
  return bytes;
}

void putPixelData(gdcm::DataSet& ds, const CineFile& cine) {
  const std::vector<char> bytes = pixelBytes(cine);
  gdcm::DataElement de(gdcm::Tag(0x7fe0, 0x0010));
  if (cine.encapsulated) {
    gdcm::SmartPointer<gdcm::SequenceOfFragments> fragments = new gdcm::SequenceOfFragments;
    gdcm::Fragment fragment;
    // Not a real JPEG stream: the reader must refuse the syntax before looking at it.
    fragment.SetByteValue(bytes.data(), static_cast<uint32_t>(bytes.size()));
    fragments->AddFragment(fragment);
    de.SetVR(gdcm::VR::OB);
    de.SetValue(*fragments);
  } else {
    de.SetVR(cine.frames.front().depth() == CV_16U ? gdcm::VR::OW : gdcm::VR::OB);
    de.SetByteValue(bytes.data(), static_cast<uint32_t>(bytes.size()));
  }
  ds.Replace(de);
}

}  // namespace

void writeCine(const std::filesystem::path& file, const CineFile& cine) {
  if (cine.frames.empty()) throw std::runtime_error("writeCine: no frames");
  const cv::Mat& first = cine.frames.front();
  const int bits = first.depth() == CV_16U ? 16 : 8;
  gdcm::Writer writer;
  gdcm::DataSet& ds = writer.GetFile().GetDataSet();
  putText(ds, 0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.12.1");  // XA image storage
  putText(ds, 0x0008, 0x0018, "UI", "1.2.826.0.1.3680043.2.1125.1." + std::to_string(cine.frames.size()));
  if (!cine.modality.empty()) putText(ds, 0x0008, 0x0060, "CS", cine.modality);
  putUs(ds, 0x0028, 0x0002, 1);
  putText(ds, 0x0028, 0x0004, "CS", cine.photometric);
  if (cine.write_number_of_frames) {
    putText(ds, 0x0028, 0x0008, "IS",
            std::to_string(cine.number_of_frames.value_or(static_cast<int>(cine.frames.size()))));
  }
  if (!cine.leave_out_rows) putUs(ds, 0x0028, 0x0010, static_cast<uint16_t>(first.rows));
  putUs(ds, 0x0028, 0x0011, static_cast<uint16_t>(first.cols));
  putUs(ds, 0x0028, 0x0100, static_cast<uint16_t>(cine.bits_allocated_override ? cine.bits_allocated_override : bits));
  const int stored = cine.bits_stored > 0 ? cine.bits_stored : bits;
  putUs(ds, 0x0028, 0x0101, static_cast<uint16_t>(stored));
  putUs(ds, 0x0028, 0x0102, static_cast<uint16_t>(stored - 1));
  putUs(ds, 0x0028, 0x0103, cine.signed_pixels ? 1 : 0);
  for (const TextTag& t : cine.tags) putText(ds, t.group, t.element, t.vr.c_str(), t.value);
  putPixelData(ds, cine);
  const auto ts = gdcm::TransferSyntax::GetTSType(cine.transfer_syntax_uid.c_str());
  writer.GetFile().GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax(ts));
  writer.SetFileName(file.c_str());
  if (!writer.Write()) throw std::runtime_error("writeCine: GDCM cannot write " + file.string());
}

std::vector<cv::Mat> movingSquare8(int n, cv::Size size) {
  std::vector<cv::Mat> frames;
  for (int i = 0; i < n; ++i) {
    cv::Mat f(size, CV_8UC1);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) f.at<uint8_t>(y, x) = static_cast<uint8_t>((x + y * size.width) % 256);
    cv::rectangle(f, cv::Rect(2 + i, 3, 4, 4), cv::Scalar(255), cv::FILLED);
    frames.push_back(f);
  }
  return frames;
}

void truncate(const std::filesystem::path& file, uintmax_t bytes) {
  std::filesystem::resize_file(file, bytes);
}

}  // namespace endoservo::dicom::testing
