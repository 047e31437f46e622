// XDMF 3 index files of the snapshot series (particles.xdmf, fields.xdmf), opened directly by
// ParaView or VisIt: a temporal collection with one grid per snapshot, pointing into the
// HDF5 files. Particles: Polyvertex topology, XYZ geometry from /position, every other
// dataset a node attribute. Fields: 3DCoRectMesh (ORIGIN_DXDYDZ) with cell-centred
// attributes. The file is rewritten whole (tmp + rename) at every snapshot, so it is always
// valid XML. Serial: call on rank 0 only.
#pragma once
#include <string>
#include <vector>

#include "ccdm/io/snapshot.hpp"

namespace ccdm::io {

class XdmfSeries {
 public:
  enum class Kind { particles, fields };
  XdmfSeries(std::string xdmf_path, Kind kind);

  // Append a snapshot (info as returned by write_particles / write_fields) and rewrite.
  void add(const SnapshotInfo& info);
  // Restart: drop snapshots later than `time` and rewrite.
  void truncate_after(double time);
  // Restart: rebuild the list from the HDF5 files `<dir>/particles_*.h5` (or fields_*.h5) whose
  // time attribute is <= up_to_time, sorted by step, and rewrite. Serial HDF5 reads.
  void rebuild_from_files(const std::string& dir, double up_to_time);

  const std::vector<SnapshotInfo>& snapshots() const { return snaps_; }
  void write() const;

 private:
  std::string path_;
  Kind kind_;
  std::vector<SnapshotInfo> snaps_;
};

// Read the header (time, step, dataset shapes) of a snapshot file written by
// write_particles / write_fields. Serial.
SnapshotInfo read_snapshot_info(const std::string& path, XdmfSeries::Kind kind);

}  // namespace ccdm::io
