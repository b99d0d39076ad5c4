#!/usr/bin/env python3
"""Cross-checks `ngf eval --contacts graspnet` against graspnetAPI's own dex-net code.

For every grasp ngf evaluated (its --json records) that passed the collision/empty check,
this runs graspnetAPI's force-closure path unchanged -- SdfFile/ObjFile loading,
ParallelJawPtGrasp3D.close_fingers, PointGraspMetrics3D.force_closure and
eval_utils.get_grasp_score over fc_list -- on the root's models/NNN/textured.{obj,sdf}, and
compares the friction score per grasp and the AP recomputed from it with ngf's.

graspnetAPI imports packages its force-closure path never calls (open3d, transforms3d,
matplotlib, sklearn, scipy, trimesh, ...); they are replaced by empty stand-in modules, and
autolab_core's points/rigid_transformations are loaded without its package __init__. Nothing
is installed. Needs checkouts of graspnet/graspnetAPI and BerkeleyAutomation/autolab_core.

  ngf eval --graspnet-root ROOT --scene S --view V --grasps G.npy --contacts graspnet --json > e.json
  python3 tools/graspnetapi_crosscheck.py --graspnetapi DIR --autolab-core DIR \
      --root ROOT --scene S --view V --eval e.json [--eval e2.json ...]
"""
import argparse
import importlib
import importlib.util
import json
import os
import sys
import types
import xml.etree.ElementTree as ET

import numpy as np

FC_LIST = [1.2, 1.0, 0.8, 0.6, 0.4, 0.2]


class Anything:
    """Stands in for any attribute of a stubbed package: callable, indexable, assignable."""

    def __getattr__(self, name):
        return Anything()

    def __call__(self, *args, **kwargs):
        return Anything()

    def __getitem__(self, key):
        return Anything()

    def __setitem__(self, key, value):
        pass


class StubModule(types.ModuleType):
    def __getattr__(self, name):
        if name.startswith('__'):
            raise AttributeError(name)
        return Anything()


def stub(name, **attrs):
    m = StubModule(name)
    m.__path__ = []  # a package, so submodules can be stubbed too
    for k, v in attrs.items():
        setattr(m, k, v)
    sys.modules[name] = m
    return m


def package(name, path):
    m = types.ModuleType(name)
    m.__path__ = [path]
    sys.modules[name] = m
    return m


def load_graspnetapi(gapi_dir, acore_dir):
    if not hasattr(np, 'int'):
        np.int = int  # removed in numpy 1.24; sdf.py still uses it
    for name in ['open3d', 'transforms3d', 'IPython', 'matplotlib', 'mpl_toolkits',
                 'mpl_toolkits.mplot3d', 'skimage', 'skimage.restoration', 'sklearn',
                 'sklearn.decomposition', 'scipy', 'scipy.spatial', 'trimesh', 'pyhull',
                 'pyhull.convex_hull', 'cvxopt', 'cv2', 'PIL', 'mayavi', 'mayavi.mlab']:
        stub(name)
    nothing = lambda *a, **k: None
    stub('transforms3d.euler', euler2mat=nothing, quat2mat=nothing, quat2euler=nothing)
    stub('transforms3d.quaternions', mat2quat=nothing, quat2axangle=nothing)
    sys.modules['matplotlib.pyplot'] = stub('matplotlib.pyplot')
    sys.modules['skimage.restoration'].denoise_bilateral = nothing
    sys.modules['sklearn.decomposition'].PCA = object
    sys.modules['mpl_toolkits.mplot3d'].Axes3D = object
    # Mesh3D asks trimesh whether the mesh is watertight only to pick a centre of mass, which
    # force closure does not use.
    sys.modules['trimesh'].Trimesh = lambda **kw: types.SimpleNamespace(
        is_watertight=False, center_mass=np.zeros(3))
    # autolab_core without its __init__ (which pulls in many unrelated packages).
    ac = package('autolab_core', os.path.join(acore_dir, 'autolab_core'))
    for sub in ['utils', 'transformations', 'primitives', 'points', 'dual_quaternion',
                'rigid_transformations']:
        importlib.import_module('autolab_core.' + sub)
    pts = sys.modules['autolab_core.points']
    rt = sys.modules['autolab_core.rigid_transformations']
    for n in ['Point', 'PointCloud', 'NormalCloud', 'Direction']:
        setattr(ac, n, getattr(pts, n))
    ac.RigidTransform = rt.RigidTransform
    ac.SimilarityTransform = rt.SimilarityTransform
    # graspnetAPI's packages without their __init__ (graspnet.py needs open3d and cv2).
    base = os.path.join(gapi_dir, 'graspnetAPI')
    package('graspnetAPI', base)
    package('graspnetAPI.utils', os.path.join(base, 'utils'))
    return importlib.import_module('graspnetAPI.utils.eval_utils')


def quat_to_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def object_poses(root, scene, view):
    path = os.path.join(root, 'scenes', 'scene_%04d' % scene, 'realsense', 'annotations',
                        '%04d.xml' % view)
    poses = {}
    for obj in ET.parse(path).getroot().iter('obj'):
        i = int(obj.find('obj_id').text)
        p = [float(v) for v in obj.find('pos_in_world').text.split()]
        q = [float(v) for v in obj.find('ori_in_world').text.split()]
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(*q)
        T[:3, 3] = p
        poses[i] = T.astype(np.float32)  # parse_posevector's float32 pose
    return poses


def ap_of(scores, top_k=50):
    mus = [0.2, 0.4, 0.6, 0.8, 1.0, 1.2]
    table = np.zeros((top_k, len(mus)))
    for k in range(1, top_k + 1):
        s = np.array(scores[:k])
        for j, mu in enumerate(mus):
            table[k - 1, j] = np.sum((s > 0) & (s <= mu)) / k
    return table.mean()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--graspnetapi', required=True, help='graspnet/graspnetAPI checkout')
    ap.add_argument('--autolab-core', required=True, help='BerkeleyAutomation/autolab_core checkout')
    ap.add_argument('--root', required=True)
    ap.add_argument('--scene', type=int, required=True)
    ap.add_argument('--view', type=int, required=True)
    ap.add_argument('--eval', nargs='+', required=True, help='ngf eval --json outputs')
    args = ap.parse_args()

    eu = load_graspnetapi(args.graspnetapi, args.autolab_core)
    from graspnetAPI.utils.rotation import matrix_to_dexnet_params
    from graspnetAPI.utils.dexnet.grasping.grasp import ParallelJawPtGrasp3D
    from graspnetAPI.utils.dexnet.grasping.grasp_quality_config import GraspQualityConfigFactory
    from graspnetAPI.utils.config import get_config

    config = get_config()
    fc_configs = {}
    for mu in FC_LIST:
        mu = round(mu, 2)
        config['metrics']['force_closure']['friction_coef'] = mu
        fc_configs[mu] = GraspQualityConfigFactory.create_config(config['metrics']['force_closure'])
    poses = object_poses(args.root, args.scene, args.view)
    models = {}
    total = agree = 0
    deltas = []
    for path in args.eval:
        with open(path) as f:
            e = json.load(f)
        if e.get('frame') != 'camera':
            sys.exit(f'{path}: needs the records in the camera frame (ngf eval --frame camera)')
        theirs, ours, mism = [], [], []
        for g in e['grasps']:
            ours.append(g['friction'])
            if g['collided'] or g['empty']:
                theirs.append(-1)
                continue
            oid = g['object_id']
            if oid not in models:
                models[oid] = eu.load_dexnet_model(
                    os.path.join(args.root, 'models', '%03d' % oid, 'textured'))
            R = np.array(g['R'], dtype=np.float64).reshape(3, 3)
            t = np.array(g['t'], dtype=np.float64)
            pose = poses[oid]
            center = t + R[:, 0] * g['depth']  # eval_grasp: the fingertip midpoint
            center = np.linalg.inv(pose) @ np.append(center, 1.0)
            R_obj = pose[:3, :3].T @ R
            binormal, approach_angle = matrix_to_dexnet_params(R_obj)
            grasp = ParallelJawPtGrasp3D(ParallelJawPtGrasp3D.configuration_from_params(
                center[:3], binormal, g['width'], approach_angle), g['depth'])
            s = eu.get_grasp_score(grasp, models[oid], FC_LIST, fc_configs)
            theirs.append(s)
            total += 1
            if abs(s - g['friction']) < 1e-9:
                agree += 1
            else:
                mism.append((g['rank'], oid, g['friction'], s, g.get('required_friction')))
        a_ours, a_theirs = ap_of(ours), ap_of(theirs)
        deltas.append(a_ours - a_theirs)
        print(f'{path}: {len(e["grasps"])} grasps, AP ngf {a_ours:.4f} graspnetAPI {a_theirs:.4f} '
              f'(ngf reports {e["ap"]:.4f}); mismatches {mism}')
    print(f'friction agreement {agree}/{total} = {100.0 * agree / max(total, 1):.2f} %; '
          f'|dAP| mean {np.mean(np.abs(deltas)):.4f} max {np.max(np.abs(deltas)):.4f} '
          f'over {len(deltas)} files')


if __name__ == '__main__':
    main()
