"""Blender side of scripts/blender-fixtures: one BVH take -> FBX + glTF, checked.

Run by scripts/blender-fixtures as
    blender --background --factory-startup --python scripts/blender_fixtures.py -- ARGS
(see --help after the `--`). Debian 12's Blender 3.4.1 (Python 3.11) is the tested version.

For one take it
  1. writes an excerpt BVH: the source's hierarchy and its first --frames frame lines
     (`Frames:` set to that count), so BVH frame i is the source's frame i;
  2. imports it with Blender's BVH importer (builtins.open wrapped to drop the 'U' of its
     'rU' mode, which Python 3.11 refuses), scaled by --metres-per-unit so that one Blender
     unit is one metre, the scene at --rate-hz exactly (fps_base 1); the importer puts BVH
     frame i on Blender frame 1 + i (it raises a frame_start below 1 to 1), so every key is
     then moved one frame earlier: BVH frame i on Blender frame i, time i / rate;
  3. checks the imported armature's bone heads against keypose's reading of the same BVH
     (--reference-csv, written by `keypose convert BVH CSV`) at every excerpt frame;
  4. exports the armature alone to FBX (binary) and glTF 2.0 with every frame keyed;
  5. re-imports each export into the same scene and measures the largest distance between
     each bone head and the BVH armature's at every excerpt frame;
  6. writes what it did and measured to --record (JSON), which the bash script gathers into
     tests/data/animation/manifest.json.
It exits non-zero (after writing nothing to --record) when any check fails.
"""

import argparse
import builtins
import contextlib
import csv
import datetime
import hashlib
import json
import math
import os
import sys
import tempfile

import bpy
from mathutils import Vector

# A difference above this between two readings of the same motion is a failure, not noise:
# single-precision storage in FBX/glTF of positions of a few metres errs by ~1e-6 m, and the
# issue's acceptance bound for keypose's readers is 1 mm per joint.
kMaxDifferenceM = 1e-4

FBX_OPTIONS = dict(
    use_selection=False,
    object_types={'ARMATURE'},
    use_armature_deform_only=False,
    add_leaf_bones=False,
    primary_bone_axis='Y',
    secondary_bone_axis='X',
    armature_nodetype='NULL',
    axis_forward='-Z',
    axis_up='Y',
    global_scale=1.0,
    apply_unit_scale=True,
    bake_space_transform=False,
    bake_anim=True,
    bake_anim_use_all_bones=True,
    bake_anim_use_nla_strips=False,
    bake_anim_use_all_actions=False,
    bake_anim_force_startend_keying=True,
    bake_anim_step=1.0,
    bake_anim_simplify_factor=0.0,
    use_metadata=True,
    use_custom_props=False,
    path_mode='AUTO',
)

GLTF_OPTIONS = dict(
    use_selection=False,
    export_yup=True,
    export_apply=False,
    export_animations=True,
    export_frame_range=True,
    export_frame_step=1,
    export_force_sampling=True,
    export_nla_strips=False,
    export_optimize_animation_size=False,
    export_anim_single_armature=True,
    export_reset_pose_bones=True,
    export_current_frame=False,
    export_def_bones=False,
    export_skins=True,
    export_morph=False,
    export_cameras=False,
    export_lights=False,
    export_extras=False,
    export_materials='NONE',
)

# FBX's header holds a creation time; a fixed one keeps regenerated files byte-comparable.
kFbxCreationTime = datetime.datetime(2000, 1, 1)


def parse_args():
    argv = sys.argv[sys.argv.index('--') + 1:] if '--' in sys.argv else []
    p = argparse.ArgumentParser(prog='blender_fixtures.py')
    p.add_argument('--name', required=True, help='take name, used for the armature object')
    p.add_argument('--bvh', required=True, help='source BVH')
    p.add_argument('--frames', type=int, required=True, help='excerpt: the first N frames')
    p.add_argument('--rate-hz', type=float, required=True, help='scene frame rate (keypose info rate_hz)')
    p.add_argument('--metres-per-unit', type=float, required=True, help='BVH import scale')
    p.add_argument('--reference-csv', required=True, help='keypose convert BVH CSV of the whole source')
    p.add_argument('--fbx', required=True, help='FBX to write')
    p.add_argument('--fbx-scale', choices=['FBX_SCALE_NONE', 'FBX_SCALE_ALL'], default='FBX_SCALE_NONE',
                   help="apply_scale_options: NONE = values in cm, UnitScaleFactor 1; ALL = values in m, UnitScaleFactor 100")
    p.add_argument('--gltf', required=True, help='glTF to write: .glb, or .gltf (+ .bin beside it)')
    p.add_argument('--record', required=True, help='JSON record to write')
    return p.parse_args(argv)


@contextlib.contextmanager
def open_without_u():
    """Blender 3.4's BVH importer opens with mode 'rU', which Python 3.11 refuses."""
    real_open = builtins.open

    def patched(file, mode='r', *args, **kwargs):
        if isinstance(mode, str) and 'U' in mode:
            mode = mode.replace('U', '') or 'r'
        return real_open(file, mode, *args, **kwargs)

    builtins.open = patched
    try:
        yield
    finally:
        builtins.open = real_open


def sha256(path):
    h = hashlib.sha256()
    with open(path, 'rb') as f:
        for block in iter(lambda: f.read(1 << 20), b''):
            h.update(block)
    return h.hexdigest()


def write_excerpt(source, frames, out_path):
    """The source's hierarchy and first `frames` frame lines; returns (joint names, frame time text)."""
    with open(source, 'r', newline='') as f:
        lines = f.read().splitlines()
    joints = []
    out = []
    i = 0
    while i < len(lines):
        words = lines[i].split()
        if words and words[0].upper() in ('ROOT', 'JOINT'):
            joints.append('_'.join(words[1:]))
        if words and words[0].lower().startswith('frames:'):
            stated = int(words[-1])
            if stated < frames:
                raise SystemExit(f'{source}: {stated} frames, fewer than the {frames} asked for')
            out.append(f'Frames: {frames}')
            frame_time_line = lines[i + 1]
            if not frame_time_line.lower().startswith('frame time:'):
                raise SystemExit(f'{source}: line {i + 2}: expected "Frame Time:"')
            out.append(frame_time_line)
            data = [l for l in lines[i + 2:] if l.strip()]
            if len(data) < frames:
                raise SystemExit(f'{source}: {len(data)} frame lines, fewer than {frames}')
            out.extend(data[:frames])
            break
        out.append(lines[i])
        i += 1
    else:
        raise SystemExit(f'{source}: no "Frames:" line')
    with open(out_path, 'w', newline='\n') as f:
        f.write('\n'.join(out) + '\n')
    return joints, frame_time_line.split(':', 1)[1].strip()


def read_reference(path, frames):
    """keypose's CSV: {point: [Vector in metres, keypose's y-up axes] per frame}."""
    factor = {'m': 1.0, 'cm': 0.01, 'mm': 0.001}
    with open(path, newline='') as f:
        rows = csv.reader(f)
        header = next(rows)
        columns = {}
        for k, name in enumerate(header[1:], start=1):
            point, axis, unit = name.rsplit('_', 2)
            columns.setdefault(point, [None, None, None, factor[unit]])['xyz'.index(axis)] = k
        points = {p: [] for p in columns}
        for n, row in enumerate(rows):
            if n == frames:
                break
            for p, (kx, ky, kz, s) in columns.items():
                points[p].append(Vector((float(row[kx]), float(row[ky]), float(row[kz]))) * s)
    return points


def blender_from_y_up(v):
    """keypose's right-handed y-up (BVH's own axes) to Blender's z-up, as the BVH importer's
    default axis_forward='-Z', axis_up='Y' maps them: (x, y, z) -> (x, -z, y)."""
    return Vector((v.x, -v.z, v.y))


def armatures():
    return [o for o in bpy.context.scene.objects if o.type == 'ARMATURE']


def heads(arm, frames):
    """{bone name: [world head per frame]}; Blender units (m), z up."""
    out = {pb.name: [] for pb in arm.pose.bones}
    scene = bpy.context.scene
    for f in frames:
        scene.frame_set(f)
        mw = arm.matrix_world
        for pb in arm.pose.bones:
            out[pb.name].append(mw @ pb.head)
    return out


def max_difference(a, b, names_b=None):
    """Largest per-joint distance between two {name: [Vector]} over common names, and the
    names of a without a partner in b."""
    worst, where, missing = 0.0, None, []
    for name, seq in a.items():
        other = b.get(name if names_b is None else names_b.get(name, name))
        if other is None:
            missing.append(name)
            continue
        for f, (p, q) in enumerate(zip(seq, other)):
            d = (p - q).length
            if d > worst:
                worst, where = d, (name, f)
    return worst, where, missing


def new_objects(before):
    return [o for o in bpy.context.scene.objects if o.name not in before]


def remove(objects):
    for o in objects:
        bpy.data.objects.remove(o, do_unlink=True)


def main():
    args = parse_args()
    scene = bpy.context.scene
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = int(round(args.rate_hz))
    scene.render.fps_base = 1.0
    if abs(scene.render.fps - args.rate_hz) > 1e-9:
        raise SystemExit(f'--rate-hz {args.rate_hz}: Blender scenes take an integer rate here')
    scene.frame_start = 0
    scene.frame_end = args.frames - 1
    frames = list(range(args.frames))

    work = tempfile.mkdtemp(prefix='blender-fixtures-')
    excerpt = os.path.join(work, args.name + '.bvh')
    joints, frame_time_text = write_excerpt(args.bvh, args.frames, excerpt)

    with open_without_u():
        bpy.ops.import_anim.bvh(
            filepath=excerpt, target='ARMATURE', global_scale=args.metres_per_unit,
            frame_start=1, use_fps_scale=False, update_scene_fps=False,
            update_scene_duration=False, use_cyclic=False, rotate_mode='NATIVE',
            axis_forward='-Z', axis_up='Y')
    (bvh_arm,) = armatures()
    for fcurve in bvh_arm.animation_data.action.fcurves:
        for key in fcurve.keyframe_points:
            key.co.x -= 1.0
            key.handle_left.x -= 1.0
            key.handle_right.x -= 1.0
        fcurve.update()
    bvh_arm.name = args.name
    bvh_arm.data.name = args.name
    scene.name = args.name  # the FBX take (AnimStack) is named after the scene
    bone_names = [b.name for b in bvh_arm.data.bones]
    if bone_names != joints:
        raise SystemExit(f'Blender bones {bone_names} are not the BVH joints {joints}')
    reference = heads(bvh_arm, frames)

    # 3. Blender's BVH import against keypose's reading of the same file.
    keypose_points = read_reference(args.reference_csv, args.frames)
    keypose_joints = {j: [blender_from_y_up(v) for v in keypose_points[j]] for j in joints}
    import_vs_keypose, where_k, missing_k = max_difference(reference, keypose_joints)
    if missing_k:
        raise SystemExit(f'keypose CSV lacks joints {missing_k}')
    end_sites = [p for p in keypose_points if p not in joints]

    # 4. Exports.
    from io_scene_fbx import export_fbx_bin
    real_header = export_fbx_bin.fbx_header_elements
    export_fbx_bin.fbx_header_elements = (
        lambda root, scene_data, time=None: real_header(root, scene_data, kFbxCreationTime))
    try:
        fbx_options = dict(FBX_OPTIONS, apply_scale_options=args.fbx_scale)
        bpy.ops.export_scene.fbx(filepath=args.fbx, **fbx_options)
    finally:
        export_fbx_bin.fbx_header_elements = real_header
    gltf_format = 'GLB' if args.gltf.endswith('.glb') else 'GLTF_SEPARATE'
    gltf_options = dict(GLTF_OPTIONS, export_format=gltf_format,
                        export_nla_strips_merged_animation_name=args.name)
    bpy.ops.export_scene.gltf(filepath=args.gltf, **gltf_options)

    # 5. Re-import each and compare.
    results = {}
    for kind, path in (('fbx', args.fbx), ('gltf', args.gltf)):
        before = {o.name for o in scene.objects}
        if kind == 'fbx':
            bpy.ops.import_scene.fbx(filepath=path, use_anim=True, anim_offset=0.0,
                                     automatic_bone_orientation=False,
                                     ignore_leaf_bones=False, use_custom_props=False)
        else:
            bpy.ops.import_scene.gltf(filepath=path)
        added = new_objects(before)
        arms = [o for o in added if o.type == 'ARMATURE']
        if len(arms) != 1:
            raise SystemExit(f'{path}: re-imported {len(arms)} armatures ({[o.name for o in added]})')
        arm = arms[0]
        # Keep the scene's range and rate: importers may change them.
        scene.render.fps, scene.render.fps_base = int(round(args.rate_hz)), 1.0
        scene.frame_start, scene.frame_end = 0, args.frames - 1
        got = heads(arm, frames)
        diff, where, missing = max_difference(reference, got)
        extra = sorted(set(got) - set(reference))
        results[kind] = dict(
            file=os.path.basename(path),
            reimported_objects=sorted(o.name for o in added),
            reimported_bones=[b.name for b in arm.data.bones],
            max_joint_difference_m=diff,
            worst_joint_frame=where,
            bones_missing=missing,
            bones_extra=extra,
        )
        remove(added)
        if missing or diff > kMaxDifferenceM:
            raise SystemExit(f'{path}: re-imported heads differ by {diff} m at {where}; missing {missing}')

    if import_vs_keypose > kMaxDifferenceM:
        raise SystemExit(f"Blender's BVH import differs from keypose's by {import_vs_keypose} m at {where_k}")

    record = dict(
        name=args.name,
        excerpt=dict(first_frame=0, frames=args.frames, rate_hz=args.rate_hz,
                     frame_time_stated=frame_time_text,
                     duration_s=args.frames / args.rate_hz,
                     last_frame_s=(args.frames - 1) / args.rate_hz),
        bvh_joints=joints,
        bvh_end_sites_not_exported=end_sites,
        metres_per_unit=args.metres_per_unit,
        blender=dict(version=bpy.app.version_string, python=sys.version.split()[0]),
        bvh_import=dict(global_scale=args.metres_per_unit, frame_start=1, use_fps_scale=False,
                        keys_moved_by_frames=-1,
                        rotate_mode='NATIVE', axis_forward='-Z', axis_up='Y',
                        scene_fps=scene.render.fps, scene_fps_base=scene.render.fps_base,
                        scene_frames=[scene.frame_start, scene.frame_end]),
        fbx=dict(file=os.path.basename(args.fbx), sha256=sha256(args.fbx),
                 options={k: (sorted(v) if isinstance(v, set) else v) for k, v in fbx_options.items()}),
        gltf=dict(file=os.path.basename(args.gltf), sha256=sha256(args.gltf),
                  options=gltf_options),
        checks=dict(
            blender_bvh_import_vs_keypose_max_m=import_vs_keypose,
            blender_bvh_import_vs_keypose_worst=where_k,
            fbx_reimport_vs_bvh_import=results['fbx'],
            gltf_reimport_vs_bvh_import=results['gltf'],
            tolerance_m=kMaxDifferenceM,
        ),
    )
    if gltf_format == 'GLTF_SEPARATE':
        binary = os.path.splitext(args.gltf)[0] + '.bin'
        record['gltf']['bin'] = dict(file=os.path.basename(binary), sha256=sha256(binary))
    with open(args.record, 'w') as f:
        json.dump(record, f, indent=2)
    print(f"blender_fixtures: {args.name}: import vs keypose {import_vs_keypose:.3g} m, "
          f"FBX {results['fbx']['max_joint_difference_m']:.3g} m, "
          f"glTF {results['gltf']['max_joint_difference_m']:.3g} m")


try:
    main()
except SystemExit as e:
    if e.code not in (None, 0):
        print(f'blender_fixtures: {e.code}', file=sys.stderr)
        sys.stderr.flush()
        os._exit(2)
    raise
except Exception:
    import traceback
    traceback.print_exc()
    sys.stderr.flush()
    os._exit(3)
