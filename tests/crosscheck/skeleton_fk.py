#!/usr/bin/env python3
"""Independent forward kinematics of the shared BVH and ASF/AMC files (numpy only).

Prints the header facts and a few world positions that tests/io/bvh_test.cpp and
tests/io/amc_test.cpp assert. Written apart from the C++ readers and in another formulation:
  BVH: whitespace tokens, world = parent · T(offset or position channels) · R1 · R2 · R3.
  AMC: the CMU viewer's form F_b = F_parent · C_parent⁻¹ · C_b · M_b with M_b = Rz · Ry · Rx and
       the bone vector in local axes C_b⁻¹ · direction · length (the C++ reader uses the
       equivalent world-axes form R_parent · C · M · C⁻¹).
Usage: skeleton_fk.py [SHARED_DATA_DIR]   (default ../shared/data beside the project)
"""
import os
import sys

import numpy as np

CMU_UNIT_M = 0.0254 / 0.45


def rot(axis, degrees):
    t = np.radians(degrees)
    c, s = np.cos(t), np.sin(t)
    if axis == 0:
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def bvh_load(path):
    toks = open(path, 'rb').read().decode().split()
    i, joints, stack = 0, [], []
    while True:
        t = toks[i]
        i += 1
        if t in ('ROOT', 'JOINT'):
            joints.append(dict(name=toks[i], parent=stack[-1] if stack else -1, ch=[]))
            i += 2
            stack.append(len(joints) - 1)
        elif t == 'End':
            joints.append(dict(name=joints[stack[-1]]['name'] + '_end', parent=stack[-1], ch=[]))
            i += 2
            stack.append(len(joints) - 1)
        elif t == 'OFFSET':
            joints[stack[-1]]['off'] = np.array([float(x) for x in toks[i:i + 3]])
            i += 3
        elif t == 'CHANNELS':
            n = int(toks[i])
            joints[stack[-1]]['ch'] = toks[i + 1:i + 1 + n]
            i += 1 + n
        elif t == '}':
            stack.pop()
        elif t == 'MOTION':
            break
    stated, frame_time = int(toks[i + 1]), toks[i + 4]
    nch = sum(len(j['ch']) for j in joints)
    vals = np.array([float(x) for x in toks[i + 5:]]).reshape(-1, nch)
    return joints, stated, frame_time, vals


def bvh_fk(joints, row):
    pos, rw, k = [], [], 0
    for j in joints:
        t, rl = j['off'].copy(), np.eye(3)
        for c in j['ch']:
            v = row[k]
            k += 1
            if c.endswith('position'):
                t['XYZ'.index(c[0])] = v
            else:
                rl = rl @ rot('XYZ'.index(c[0]), v)
        if j['parent'] < 0:
            pos.append(t)
            rw.append(rl)
        else:
            p = j['parent']
            pos.append(pos[p] + rw[p] @ t)
            rw.append(rw[p] @ rl)
    return np.array(pos)


def asf_load(path):
    lines = open(path).read().replace('\r', '').split('\n')
    bones, order, parent, sec, cur = {}, [], {}, None, None
    for line in lines:
        t = line.split('#')[0].replace('(', ' ').replace(')', ' ').split()
        if not t:
            continue
        if t[0].startswith(':'):
            sec = t[0]
            continue
        if sec == ':bonedata':
            if t[0] == 'begin':
                cur = {'dof': []}
            elif t[0] == 'end':
                bones[cur['name']] = cur
                order.append(cur['name'])
            elif t[0] == 'name':
                cur['name'] = t[1]
            elif t[0] == 'direction':
                # A direction; its length is the 'length' field (CMU's are unit vectors to
                # ~1e-6; the CMU viewer uses them unnormalised, < 3e-7 m away on these files).
                d = np.array([float(x) for x in t[1:4]])
                cur['dir'] = d / np.linalg.norm(d)
            elif t[0] == 'length':
                cur['len'] = float(t[1])
            elif t[0] == 'axis':
                a = [float(x) for x in t[1:4]]
                cur['C'] = rot(2, a[2]) @ rot(1, a[1]) @ rot(0, a[0])
            elif t[0] == 'dof':
                cur['dof'] = t[1:]
        elif sec == ':hierarchy' and t[0] not in ('begin', 'end'):
            for c in t[1:]:
                parent[c] = t[0]
    return bones, order, parent


def amc_load(path):
    frames = []
    for line in open(path).read().replace('\r', '').split('\n'):
        t = line.split()
        if not t or t[0][0] in ':#':
            continue
        if len(t) == 1 and t[0].isdigit():
            frames.append({})
        else:
            frames[-1][t[0]] = [float(x) for x in t[1:]]
    return frames


def amc_fk(bones, order, parent, frame):
    r = frame['root']
    frm = {'root': rot(2, r[5]) @ rot(1, r[4]) @ rot(0, r[3])}
    cinv = {'root': np.eye(3)}
    end = {'root': np.array(r[:3])}
    while len(end) < len(order) + 1:
        for n in order:
            if n in end or parent[n] not in end:
                continue
            b, p = bones[n], parent[n]
            a = dict(zip(b['dof'], frame.get(n, [])))
            m = rot(2, a.get('rz', 0)) @ rot(1, a.get('ry', 0)) @ rot(0, a.get('rx', 0))
            frm[n] = frm[p] @ cinv[p] @ b['C'] @ m
            cinv[n] = b['C'].T
            end[n] = end[p] + frm[n] @ (b['C'].T @ b['dir'] * b['len'])
    return np.array([end['root']] + [end[n] for n in order])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, '..', '..', '..', 'shared', 'data')
    for name, scale in (('assimp_cmu_01_01_cgspeed-mb.bvh', CMU_UNIT_M),
                        ('bandai1_dance-short_normal_001.bvh', 1.0)):
        joints, stated, ft, vals = bvh_load(os.path.join(data, 'motion', 'bvh', name))
        print(f'{name}: Frames: {stated}, frame lines {len(vals)}, Frame Time {ft}, '
              f'points {len(joints)}, first {joints[0]["name"]}')
        for f in (0, len(vals) // 2, len(vals) - 1):
            p = bvh_fk(joints, vals[f]) * scale
            for i in (0, 3, len(joints) - 1):
                print(f'  frame {f} point {i} {joints[i]["name"]}: '
                      + ', '.join(f'{x:.12g}' for x in p[i]))
    for asf, amc in (('cmu_05.asf', 'cmu_05_02.amc'), ('cmu_60.asf', 'cmu_60_10.amc')):
        bones, order, parent = asf_load(os.path.join(data, 'motion', 'amc', asf))
        frames = amc_load(os.path.join(data, 'motion', 'amc', amc))
        print(f'{amc}: frames {len(frames)}, points {len(order) + 1}, bones {len(order)}')
        for f in (0, len(frames) // 2, len(frames) - 1):
            p = amc_fk(bones, order, parent, frames[f]) * CMU_UNIT_M
            for i in (0, 3, 16, 22):
                name = (['root'] + order)[i]
                print(f'  frame {f} point {i} {name}: ' + ', '.join(f'{x:.12g}' for x in p[i]))


if __name__ == '__main__':
    main()
