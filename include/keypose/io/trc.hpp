// TRC (Motion Analysis; OpenSim, Pose2Sim): tab-separated marker trajectories. Reader, writer.
#pragma once

#include <string>

#include "keypose/motion/clip.hpp"

namespace keypose::io {

/// Reads a TRC file: the header lines (PathFileType, DataRate/CameraRate/NumFrames/NumMarkers/
/// Units/OrigDataRate/…), marker names, X1/Y1/Z1 line, then Frame#, Time, x y z per marker.
/// Header lines padded with tabs, mm or m, a time column that starts below 0 or at 1/rate,
/// missing values (empty fields) as NaN, dead markers (0, 0, 0 in every frame) as NaN with a
/// warning. NumFrames that disagrees with the data lines: the lines win, with a warning.
/// The PathFileType line and the X1/Y1/Z1 line may be absent; marker names may be one or three
/// tabs apart. Rate: DataRate (else CameraRate); the time column only sets `first_time_s` (it is
/// often rounded to 3 decimals) and is checked against the rate (a warning). Up axis: y, by
/// OpenSim's convention (`up_axis_stated = false`: TRC does not say). Every header key and value
/// is kept in `facts`. Throws InputError naming the file and line.
motion::RawMotion read_trc(const std::string& path);

/// Writes a TRC (OpenSim's layout) to a temporary name renamed when complete; gaps as empty
/// fields. Returns warnings about what a TRC reader will take differently: a point at 0, 0, 0 in
/// every frame is written as such, but TRC readers (ours, OpenSim's) read it as a dead marker.
std::vector<std::string> write_trc(const std::string& path, const motion::RawMotion& motion);

/// Writes CSV: one header line ("time_s,<name>_x_<unit>,<name>_y_<unit>,<name>_z_<unit>,…", unit
/// m, cm or mm), then one row per frame:
/// time, then x, y, z of each marker in the motion's unit; missing samples empty. Names holding
/// a comma or a quote are quoted (RFC 4180). Numbers are written in the shortest form that reads
/// back to the same double. Atomic like write_trc.
void write_csv(const std::string& path, const motion::RawMotion& motion);

/// Reads a CSV as write_csv writes it. The rate comes from the time column (or `rate_hz` when
/// > 0, which it must be for a single row); the unit from the column names, or, when they carry
/// none ("<name>_x"), guessed from the body's size (m, cm or mm; `unit_stated = false`, with a
/// warning); the up axis is not stored (y assumed, `up_axis_stated = false`). Throws InputError naming the file and line.
motion::RawMotion read_csv(const std::string& path, double rate_hz = 0.0);

}  // namespace keypose::io
