// XDMF index files of the snapshot series (see xdmf.hpp).
#include "ccdm/io/xdmf.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ccdm/io/run_files.hpp"
#include "h5_util.hpp"

namespace ccdm::io {

namespace fs = std::filesystem;
using namespace detail;

namespace {
std::string xml_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&':
        r += "&amp;";
        break;
      case '<':
        r += "&lt;";
        break;
      case '>':
        r += "&gt;";
        break;
      case '"':
        r += "&quot;";
        break;
      default:
        r += c;
    }
  }
  return r;
}
std::string num(double v) { return fmt::format("{:.17g}", v); }

std::string data_item(const std::string& dims, const DatasetInfo& d, const std::string& file) {
  return fmt::format(R"(<DataItem Dimensions="{}" NumberType="{}" Precision="{}" Format="HDF">{}:/{}</DataItem>)", dims,
                     d.integer ? "Int" : "Float", d.precision, xml_escape(file), xml_escape(d.name));
}
}  // namespace

XdmfSeries::XdmfSeries(std::string xdmf_path, Kind kind) : path_(std::move(xdmf_path)), kind_(kind) {}

void XdmfSeries::add(const SnapshotInfo& info) {
  snaps_.push_back(info);
  write();
}

void XdmfSeries::truncate_after(double time) {
  std::erase_if(snaps_, [time](const SnapshotInfo& s) { return s.time > time; });
  write();
}

void XdmfSeries::rebuild_from_files(const std::string& dir, double up_to_time) {
  snaps_.clear();
  const std::string prefix = kind_ == Kind::particles ? "particles_" : "fields_";
  if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (!n.starts_with(prefix) || !n.ends_with(".h5")) continue;
      // A snapshot cut short by a crash is not part of the series (a restart rewrites the
      // snapshots after its checkpoint anyway).
      SnapshotInfo s;
      try {
        s = read_snapshot_info(e.path().string(), kind_);
      } catch (const std::exception& ex) {
        std::fprintf(stderr, "ccdm: warning: %s is unreadable and left out of %s (%s)\n", n.c_str(), path_.c_str(),
                     ex.what());
        continue;
      }
      if (s.time <= up_to_time) snaps_.push_back(std::move(s));
    }
  }
  std::sort(snaps_.begin(), snaps_.end(), [](const auto& a, const auto& b) { return a.step < b.step; });
  write();
}

void XdmfSeries::write() const {
  const fs::path xdir = fs::path(path_).parent_path().empty() ? fs::path(".") : fs::path(path_).parent_path();
  std::string x;
  x += "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n <Domain>\n";
  x += fmt::format("  <Grid Name=\"{}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
                   kind_ == Kind::particles ? "particles" : "fields");
  for (const auto& s : snaps_) {
    const std::string file = fs::proximate(fs::path(s.file), xdir).string();
    x += fmt::format("   <Grid Name=\"step_{:06d}\" GridType=\"Uniform\">\n    <Time Value=\"{}\"/>\n", s.step,
                     num(s.time));
    if (kind_ == Kind::particles) {
      const std::int64_t n = s.n_particles;
      x +=
          fmt::format("    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\"/>\n", n);
      for (const auto& d : s.datasets)
        if (d.name == "position")
          x += fmt::format("    <Geometry GeometryType=\"XYZ\">\n     {}\n    </Geometry>\n",
                           data_item(fmt::format("{} 3", n), d, file));
      for (const auto& d : s.datasets) {
        if (d.name == "position") continue;
        if (!(d.inner.empty() || (d.inner.size() == 1 && d.inner[0] == 3))) continue;
        const bool vec = !d.inner.empty();
        x +=
            fmt::format("    <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"Node\">\n     {}\n    </Attribute>\n",
                        xml_escape(d.name), vec ? "Vector" : "Scalar",
                        data_item(vec ? fmt::format("{} 3", n) : fmt::format("{}", n), d, file));
      }
    } else {
      const auto& c = s.cells;
      x += fmt::format("    <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"{} {} {}\"/>\n", c[2] + 1, c[1] + 1,
                       c[0] + 1);
      x += fmt::format(
          "    <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
          "     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">{} {} {}</DataItem>\n"
          "     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">{} {} {}</DataItem>\n"
          "    </Geometry>\n",
          num(s.origin.z), num(s.origin.y), num(s.origin.x), num(s.spacing.z), num(s.spacing.y), num(s.spacing.x));
      for (const auto& d : s.datasets) {
        const bool vec = !d.inner.empty();
        const std::string dims =
            vec ? fmt::format("{} {} {} 3", c[2], c[1], c[0]) : fmt::format("{} {} {}", c[2], c[1], c[0]);
        x +=
            fmt::format("    <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"Cell\">\n     {}\n    </Attribute>\n",
                        xml_escape(d.name), vec ? "Vector" : "Scalar", data_item(dims, d, file));
      }
    }
    x += "   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
  const std::string tmp = path_ + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    CCDM_CHECK(out.good(), "cannot write " + tmp);
    out << x;
    out.flush();
    CCDM_CHECK(out.good(), "cannot write " + tmp);
  }
  fs::rename(tmp, path_);
}

namespace {
struct IterData {
  std::vector<std::string> names;
};
herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<IterData*>(data)->names.emplace_back(name);
  return 0;
}
}  // namespace

SnapshotInfo read_snapshot_info(const std::string& path, XdmfSeries::Kind kind) {
  H5 file = open_file_serial(path);
  SnapshotInfo s;
  s.file = path;
  s.time = read_attr_doubles(file, "time").at(0);
  s.step = read_attr_ints(file, "step").at(0);
  const std::size_t lead = kind == XdmfSeries::Kind::particles ? 1 : 3;
  if (kind == XdmfSeries::Kind::fields) {
    const auto c = read_attr_ints(file, "cells");
    const auto o = read_attr_doubles(file, "origin"), h = read_attr_doubles(file, "spacing");
    s.cells = {int(c.at(0)), int(c.at(1)), int(c.at(2))};
    s.origin = {o.at(0), o.at(1), o.at(2)};
    s.spacing = {h.at(0), h.at(1), h.at(2)};
  }
  IterData it;
  h5_check_err(H5Literate(file, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_name, &it), "H5Literate");
  for (const auto& name : it.names) {
    H5 dset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose, ("no dataset " + name).c_str());
    H5 type(H5Dget_type(dset), H5Tclose, "H5Dget_type");
    const auto dims = shape_of(file, name);
    if (dims.size() < lead) continue;
    DatasetInfo d;
    d.name = name;
    d.inner.assign(dims.begin() + std::ptrdiff_t(lead), dims.end());
    d.integer = H5Tget_class(type) == H5T_INTEGER;
    d.precision = int(H5Tget_size(type));
    if (kind == XdmfSeries::Kind::particles) s.n_particles = std::int64_t(dims[0]);
    s.datasets.push_back(std::move(d));
  }
  // position first, as write_particles reports it
  std::stable_sort(s.datasets.begin(), s.datasets.end(), [](const DatasetInfo& a, const DatasetInfo& b) {
    return a.name == "position" && b.name != "position";
  });
  return s;
}

}  // namespace ccdm::io
