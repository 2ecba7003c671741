// C3D (c3d.org): the biomechanics standard. Reader for every processor format and storage kind
// found in practice, and a writer (float, Intel) for reconstructed motion. docs/formats.md, "C3D",
// lists every quirk handled and what the reader reports for each shared test file.
#pragma once

#include <string>

#include "keypose/motion/clip.hpp"

namespace keypose::io {

/// Reads the 3-D points of a C3D file as stored: Intel, DEC (VAX floats, converted exactly) or
/// MIPS (big-endian); int16 (× POINT:SCALE) or float storage; gaps (residual word < 0, or NaN
/// coordinates) as NaN; labels from POINT:LABELS/LABELS2…, cleaned (a single subject's prefix
/// stripped, duplicates made unique, missing ones named P<n>); points that POINT:ANGLES, FORCES,
/// MOMENTS, POWERS, SCALARS or REACTIONS list as model outputs dropped; units from POINT:UNITS
/// (absent: metres when the data's scale says so, else mm; unit_stated = false); up axis from
/// POINT:Y_SCREEN (absent: z, up_axis_stated = false); rate from POINT:RATE or the header, as
/// stored; first frame → first_time_s = (first − 1) / rate. Analog data is skipped.
/// Header/parameter disagreements and data shorter than announced are warnings (what the data
/// size proves wins); nothing past the end is read, and nothing the file merely claims is
/// allocated. `facts` holds processor, storage, scale, frame counts, DATA_START, analog, first
/// frame and what was dropped or assumed.
/// Throws InputError naming the file and the byte offset of the problem.
motion::RawMotion read_c3d(const std::string& path);

/// Writes points as a float, Intel-format C3D: header, parameter section (POINT:USED,
/// POINT:SCALE = −1, POINT:RATE, POINT:DATA_START, POINT:FRAMES (+ LONG_FRAMES beyond 65535),
/// POINT:LABELS (+ LABELS2… beyond 255), POINT:UNITS, POINT:X_SCREEN/Y_SCREEN from up_axis,
/// ANALOG:USED = 0, TRIAL:ACTUAL_START_FIELD/END_FIELD), then the frames; first frame =
/// 1 + round(first_time_s × rate). A sample with any non-finite coordinate is written as a gap
/// (residual −1), present samples with residual 0. Written to a temporary name renamed when
/// complete. Throws InputError naming the path when the motion cannot be written (sizes that do
/// not match, no points or frames, a rate outside (0, 1e6] Hz, a name over 255 bytes).
void write_c3d(const std::string& path, const motion::RawMotion& motion);

}  // namespace keypose::io
