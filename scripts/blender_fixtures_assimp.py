"""Checks a Blender-made file through assimp, independently of Blender and of keypose's readers.

Usage: python3 scripts/blender_fixtures_assimp.py DUMP.xml KEYPOSE.csv FRAMES METRES_PER_UNIT
DUMP.xml is `assimp dump FILE DUMP.xml -s` (raw scene: node tree, rest matrices, node
animations); KEYPOSE.csv is `keypose convert BVH CSV` of the source take. Joint world positions
by forward kinematics over every node from the scene root (keys sampled per key index: one key
per frame), times METRES_PER_UNIT (what assimp's numbers are in: FBX UnitScaleFactor / 100, glTF
1), against keypose's of the first FRAMES frames. Prints one JSON object; exit 1 when a joint
differs by more than kMaxDifferenceM. Run by scripts/blender-fixtures.
"""
import csv, json, math, sys, xml.etree.ElementTree as ET

# The dump prints 6 decimals: ~1e-6 of a unit per value.
kMaxDifferenceM = 1e-4

def mat(text):
    v = [float(x) for x in text.split()]
    return [v[0:4], v[4:8], v[8:12], v[12:16]]

def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]

def trs(t, q, s):
    x, y, z, w = q
    r = [[1 - 2*(y*y + z*z), 2*(x*y - z*w), 2*(x*z + y*w)],
         [2*(x*y + z*w), 1 - 2*(x*x + z*z), 2*(y*z - x*w)],
         [2*(x*z - y*w), 2*(y*z + x*w), 1 - 2*(x*x + y*y)]]
    return [[r[0][0]*s[0], r[0][1]*s[1], r[0][2]*s[2], t[0]],
            [r[1][0]*s[0], r[1][1]*s[1], r[1][2]*s[2], t[1]],
            [r[2][0]*s[0], r[2][1]*s[1], r[2][2]*s[2], t[2]],
            [0, 0, 0, 1]]

xml_path, csv_path, frames, scale_to_m = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
root = ET.parse(xml_path).getroot()
scene_node = root.find('.//Scene/Node') if root.find('.//Scene/Node') is not None else root.find('.//Node')
parents, rest, order = {}, {}, []
def walk(node, parent):
    name = node.get('name'); order.append(name); parents[name] = parent
    rest[name] = mat(node.find('Matrix4').text)
    nl = node.find('NodeList')
    if nl is not None:
        for c in nl.findall('Node'):
            walk(c, name)
walk(scene_node, None)
anim = root.find('.//Animation')
tps = float(anim.get('tick_cnt'))
channels = {}
for na in anim.iter('NodeAnim'):
    def keys(tag):
        return [(float(k.get('time')), [float(x) for x in k.text.split()]) for k in na.iter(tag)]
    channels[na.get('node')] = (keys('PositionKey'), keys('RotationKey'), keys('ScalingKey'))
times = [t for t, _ in next(iter(channels.values()))[0]]
dt = [b - a for a, b in zip(times, times[1:])]
if any(len(c[i]) != frames for c in channels.values() for i in range(3)):
    sys.exit(f'{xml_path}: a channel does not hold {frames} keys')
ref = {}
with open(csv_path) as f:
    r = csv.reader(f); header = next(r)
    unit = {'m': 1, 'cm': .01, 'mm': .001}[header[1].rsplit('_', 1)[1]]
    rows = [list(map(float, row)) for _, row in zip(range(frames), r)]
    for k in range(1, len(header), 3):
        ref[header[k].rsplit('_', 2)[0]] = [(row[k]*unit, row[k+1]*unit, row[k+2]*unit) for row in rows]
worst, where, compared = 0, None, set()
for f in range(frames):
    world = {}
    for name in order:
        local = rest[name]
        if name in channels:
            p, q, s = (c[f][1] for c in channels[name])
            local = trs(p, q, s)
        world[name] = local if parents[name] is None else mul(world[parents[name]], local)
    for name, m in world.items():
        if name in ref:
            compared.add(name)
            pos = [m[i][3] * scale_to_m for i in range(3)]
            d = math.dist(pos, ref[name][f])
            if d > worst: worst, where = d, (name, f)
print(json.dumps(dict(
    animation=anim.get('name'), ticks_per_second=tps, duration_ticks=float(anim.get('duration')),
    keys=len(times), first_key_ticks=times[0], last_key_ticks=times[-1],
    key_rate_hz=tps * (len(times) - 1) / (times[-1] - times[0]),
    keys_uniform=max(dt) - min(dt) < 1e-3 * max(dt),
    nodes=len(order), animated_nodes=len(channels), joints_compared=len(compared),
    keypose_points_not_in_file=sorted(set(ref) - compared),
    nodes_not_keypose_points=[n for n in order if n not in ref],
    metres_per_unit=scale_to_m, max_joint_difference_m=worst, worst_joint_frame=where)))
if len(compared) == 0 or worst > kMaxDifferenceM:
    sys.exit(f'{xml_path}: assimp FK differs from keypose by {worst} m at {where}')
