#!/usr/bin/env python3
"""Drives ngf-server from a Python client generated from proto/ngf/v1/ngf.proto alone.

The point of this test is that the public API is usable without any of ngf's own code: the
stubs are generated at run time into a temporary directory (nothing generated is committed),
the frame is synthesised with the standard library only (array/struct, no numpy), and every
check goes through the wire.

  python3 tests/server/python_client_test.py --server build/server/ngf-server --proto-dir proto

Exit status: 0 = passed, 1 = a check failed, 77 = skipped (no usable grpcio / protobuf / code
generator on this machine; ctest maps 77 to "skipped").

Code generation. We use Debian's `protoc` (protobuf-compiler 3.21) with its `--python_out`, plus
`/usr/bin/grpc_python_plugin` (protobuf-compiler-grpc 1.51) for the service stubs:

  protoc -I<proto-dir> --python_out=T --plugin=protoc-gen-grpc_python=/usr/bin/grpc_python_plugin
         --grpc_python_out=T ngf/v1/ngf.proto

Why not `python3 -m grpc_tools.protoc`: Debian's python3-grpc-tools is 1.14 and bundles
libprotoc 3.5.1. Its output does run against python3-protobuf 3.21 here, but only because
Debian's runtime uses the "cpp" backend: it is the pre-3.20 style that builds descriptors by
calling `_descriptor.FieldDescriptor(...)` directly, which protobuf's upb backend (the default
of pip's protobuf >= 4.21) rejects with "Descriptors cannot be created directly". protoc 3.21
and grpc_python_plugin 1.51 are the same versions as python3-protobuf and python3-grpcio, so
their output matches the runtime exactly. grpc_tools.protoc remains a fallback for machines that
have it but no protoc / plugin (e.g. a pip-only environment, whose grpcio-tools is current).
"""

import argparse
import array
import os
import queue
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

SKIP = 77
DEBIAN_PYTHON = "/usr/bin/python3"


def _import_grpc_or_reexec():
    """Returns the grpc module; re-runs this script under Debian's python3 if the interpreter
    that started it (e.g. a pyenv shim first on PATH) has no grpcio / protobuf."""
    try:
        import grpc
        import google.protobuf
        return grpc if google.protobuf else None
    except ImportError as e:
        missing = str(e)
    if (os.environ.get("NGF_PYTHON_CLIENT_TEST_REEXEC") != "1" and os.path.exists(DEBIAN_PYTHON)
            and os.path.realpath(sys.executable) != os.path.realpath(DEBIAN_PYTHON)):
        env = dict(os.environ, NGF_PYTHON_CLIENT_TEST_REEXEC="1")
        sys.stdout.flush()
        os.execve(DEBIAN_PYTHON, [DEBIAN_PYTHON, os.path.abspath(__file__)] + sys.argv[1:], env)
    print(f"SKIP: {sys.executable} cannot import grpc / google.protobuf ({missing}); "
          "install python3-grpcio and python3-protobuf", file=sys.stderr)
    sys.exit(SKIP)


grpc = _import_grpc_or_reexec()

PROTO_REL = os.path.join("ngf", "v1", "ngf.proto")
RPC_TIMEOUT_S = 60.0

# The camera: a D435 colour stream at 1/8 resolution.
WIDTH, HEIGHT = 160, 90
FX = FY = 114.0
CX, CY = 79.5, 44.5

CAMERA_HEIGHT_M = 0.40  # the camera centre, straight above the table's origin
# A box at the table's centre: 6 cm (x) × 4 cm (y) × 5 cm tall.
BOX_HALF_X, BOX_HALF_Y, BOX_HEIGHT = 0.03, 0.02, 0.05

# T_W_C (row-major 4×4, camera points → table points). OpenCV camera looking straight down:
# x_c = x_w, y_c = −y_w, z_c = −z_w, i.e. R_W_C = diag(1, −1, −1) (det +1), t = (0, 0, 0.4).
T_W_C = [1.0, 0.0, 0.0, 0.0,
         0.0, -1.0, 0.0, 0.0,
         0.0, 0.0, -1.0, CAMERA_HEIGHT_M,
         0.0, 0.0, 0.0, 1.0]


class TestFailure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise TestFailure(message)


# --------------------------------------------------------------------------- code generation

def generate_stubs(proto_dir, out_dir):
    """Writes ngf/v1/ngf_pb2.py and ngf_pb2_grpc.py into out_dir; returns a description of the
    generator used. See the module docstring for the choice."""
    proto_file = os.path.join(proto_dir, PROTO_REL)
    if not os.path.isfile(proto_file):
        raise TestFailure(f"no {PROTO_REL} under --proto-dir {proto_dir}")
    protoc = shutil.which("protoc")
    plugin = shutil.which("grpc_python_plugin") or (
        "/usr/bin/grpc_python_plugin" if os.path.exists("/usr/bin/grpc_python_plugin") else None)
    attempts = []
    if protoc and plugin:
        attempts.append((f"{protoc} --python_out + {plugin}",
                         [protoc, f"-I{proto_dir}", f"--python_out={out_dir}",
                          f"--plugin=protoc-gen-grpc_python={plugin}",
                          f"--grpc_python_out={out_dir}", PROTO_REL]))
    attempts.append((f"{sys.executable} -m grpc_tools.protoc",
                     [sys.executable, "-m", "grpc_tools.protoc", f"-I{proto_dir}",
                      f"--python_out={out_dir}", f"--grpc_python_out={out_dir}", PROTO_REL]))
    errors = []
    for name, cmd in attempts:
        r = subprocess.run(cmd, cwd=proto_dir, capture_output=True, text=True)
        generated = all(os.path.isfile(os.path.join(out_dir, "ngf", "v1", f))
                        for f in ("ngf_pb2.py", "ngf_pb2_grpc.py"))
        if r.returncode == 0 and generated:
            return name
        errors.append(f"{name}: exit {r.returncode}: {r.stderr.strip()}")
    print("SKIP: cannot generate Python stubs:\n  " + "\n  ".join(errors), file=sys.stderr)
    sys.exit(SKIP)


def import_stubs(out_dir):
    sys.path.insert(0, out_dir)
    from ngf.v1 import ngf_pb2, ngf_pb2_grpc  # noqa: E402 (generated just now)
    return ngf_pb2, ngf_pb2_grpc


# --------------------------------------------------------------------------- the server

class Server:
    """ngf-server on a free port; stdout is drained by a thread, stderr goes to a file so that
    it can be shown when something fails."""

    def __init__(self, binary, workdir):
        if not os.access(binary, os.X_OK):
            raise TestFailure(f"--server {binary} is not an executable file")
        self.stderr_path = os.path.join(workdir, "ngf-server.stderr")
        self._stderr = open(self.stderr_path, "wb")
        self.proc = subprocess.Popen(
            [binary, "--address", "127.0.0.1:0", "--quiet"],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=self._stderr)
        self._lines = queue.Queue()
        self.stdout_lines = []
        threading.Thread(target=self._drain, daemon=True).start()
        self.port = None

    def _drain(self):
        for raw in self.proc.stdout:
            line = raw.decode("utf-8", "replace").rstrip("\n")
            self.stdout_lines.append(line)
            self._lines.put(line)
        self._lines.put(None)  # EOF

    def stderr_text(self):
        self._stderr.flush()
        with open(self.stderr_path, "rb") as f:
            return f.read().decode("utf-8", "replace")

    def died_message(self, what):
        return (f"ngf-server {what} (exit status {self.proc.returncode}).\n"
                f"--- its stdout ---\n" + "\n".join(self.stdout_lines) +
                f"\n--- its stderr ---\n{self.stderr_text()}")

    def wait_for_port(self, timeout_s=30.0):
        deadline = time.monotonic() + timeout_s
        pattern = re.compile(r"ngf-server listening on 127\.0\.0\.1:(\d+)")
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TestFailure(f"ngf-server printed no 'listening on' line within {timeout_s:.0f} s"
                                  f"\n--- its stderr ---\n{self.stderr_text()}")
            try:
                line = self._lines.get(timeout=min(left, 0.5))
            except queue.Empty:
                if self.proc.poll() is not None:
                    raise TestFailure(self.died_message("exited before listening"))
                continue
            if line is None:
                self.proc.wait(timeout=5)
                raise TestFailure(self.died_message("exited before listening"))
            m = pattern.search(line)
            if m:
                self.port = int(m.group(1))
                check(0 < self.port < 65536, f"bad port in {line!r}")
                return self.port

    def check_alive(self):
        if self.proc.poll() is not None:
            raise TestFailure(self.died_message("died during the test"))

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self._stderr.close()


# --------------------------------------------------------------------------- the frame

def synthetic_frame():
    """Depth (uint16 little-endian millimetres) and RGB8 of the box on the table seen from
    T_W_C, without numpy. A pixel's ray is ((u+0.5−cx)/fx, (v+0.5−cy)/fy, 1) in C (the principal
    point is measured from the top-left pixel's corner); in W it is (x_c, −y_c, −1)·z from the
    camera centre. The ray meets the box's top (z_w = 5 cm, depth 0.35 m) if its point at that
    depth lies in the box's footprint; otherwise the table (z_w = 0, depth 0.40 m): the box's
    sides face away from a camera above its centre."""
    depth = array.array("H")
    color = bytearray()
    top_depth = CAMERA_HEIGHT_M - BOX_HEIGHT
    box_pixels = 0
    for v in range(HEIGHT):
        for u in range(WIDTH):
            x_c = (u + 0.5 - CX) / FX
            y_c = (v + 0.5 - CY) / FY
            x_w, y_w = x_c * top_depth, -y_c * top_depth
            if abs(x_w) <= BOX_HALF_X and abs(y_w) <= BOX_HALF_Y:
                depth.append(round(top_depth * 1000.0))
                color += bytes((200, 40, 30))  # a red box
                box_pixels += 1
            else:
                depth.append(round(CAMERA_HEIGHT_M * 1000.0))
                # A faint checker on the grey table, so the colour has some texture.
                x_t, y_t = x_c * CAMERA_HEIGHT_M, -y_c * CAMERA_HEIGHT_M
                g = 150 if (int((x_t + 1.0) / 0.02) + int((y_t + 1.0) / 0.02)) % 2 else 170
                color += bytes((g, g, g))
    if sys.byteorder != "little":
        depth.byteswap()
    data = depth.tobytes()
    assert len(data) == WIDTH * HEIGHT * 2 and len(color) == WIDTH * HEIGHT * 3
    assert box_pixels > 100, box_pixels  # the box is about 20 × 13 pixels
    return data, bytes(color), box_pixels


# --------------------------------------------------------------------------- the test

def expect_error(call, code, substring, what):
    try:
        call()
    except grpc.RpcError as e:
        check(e.code() == code,
              f"{what}: expected {code.name}, got {e.code().name}: {e.details()!r}")
        if substring:
            check(substring in (e.details() or ""),
                  f"{what}: the error's details {e.details()!r} do not mention {substring!r}")
        return e
    raise TestFailure(f"{what}: expected {code.name}, but the call succeeded")


def run(args, pb, pb_grpc, server):
    t0 = time.monotonic()
    port = server.wait_for_port(30.0)
    print(f"ngf-server listening on port {port} ({time.monotonic() - t0:.2f} s)")
    channel = grpc.insecure_channel(f"127.0.0.1:{port}")
    try:
        grpc.channel_ready_future(channel).result(timeout=10)
        stub = pb_grpc.NgfStub(channel)
        intrinsics = pb.Intrinsics(width=WIDTH, height=HEIGHT, fx=FX, fy=FY, cx=CX, cy=CY)
        pose = pb.Transform(matrix=T_W_C)

        # CreateScene.
        info = stub.CreateScene(pb.CreateSceneRequest(
            scene_id="py-client",
            bounds=pb.Bounds(min_x=-0.15, min_y=-0.15, min_z=-0.01,
                             max_x=0.15, max_y=0.15, max_z=0.15),
            intrinsics=intrinsics,
            options=pb.SceneOptions(graspness=pb.GRASPNESS_GEOMETRIC, iterations_first=40,
                                    iterations=8, rays=400, seed=11)),
            timeout=RPC_TIMEOUT_S)
        check(info.scene_id == "py-client", f"CreateScene: scene_id {info.scene_id!r}")
        check(info.num_views == 0, f"CreateScene: num_views {info.num_views} != 0")
        print(f"CreateScene: {info.scene_id}, graspness model {info.graspness_model!r}")

        # Observe one synthetic frame.
        depth_data, color_data, box_pixels = synthetic_frame()
        observe = pb.ObserveRequest(
            scene_id="py-client", intrinsics=intrinsics, T_W_C=pose,
            depth=pb.DepthImage(width=WIDTH, height=HEIGHT, encoding=pb.DEPTH_RAW_Z16,
                                depth_scale_m=0.001, data=depth_data),
            color=pb.ColorImage(width=WIDTH, height=HEIGHT, encoding=pb.COLOR_RAW_RGB8,
                                data=color_data))
        t = time.monotonic()
        reply = stub.Observe(observe, timeout=RPC_TIMEOUT_S)
        check(reply.scene.num_views == 1, f"Observe: num_views {reply.scene.num_views} != 1")
        check(reply.scene.mesh_vertices > 0, "Observe: the scene has no mesh after the frame")
        print(f"Observe: {box_pixels} box pixels, mesh {reply.scene.mesh_vertices} vertices / "
              f"{reply.scene.mesh_triangles} triangles, engine {reply.timings.total_ms:.0f} ms "
              f"(call {time.monotonic() - t:.2f} s)")

        # GetScene.
        info = stub.GetScene(pb.GetSceneRequest(scene_id="py-client"), timeout=RPC_TIMEOUT_S)
        check(info.num_views == 1, f"GetScene: num_views {info.num_views} != 1")
        check(info.version == 1, f"GetScene: version {info.version} != 1")

        # PlanNext with a cap of candidates around the box.
        plan = stub.PlanNext(pb.PlanNextRequest(
            scene_id="py-client",
            cap=pb.CapGenerator(current_T_W_C=pose, center_x=0.0, center_y=0.0, center_z=0.02,
                                count=6),
            policy=pb.POLICY_GRASPNESS_INCONSISTENCY), timeout=RPC_TIMEOUT_S)
        n = len(plan.candidates)
        check(n > 0, "PlanNext: no candidates")
        check(0 <= plan.choice < n, f"PlanNext: choice {plan.choice} not in [0, {n})")
        check(plan.candidates[plan.choice].has_gain, "PlanNext: the chosen candidate has no gain")
        for i, c in enumerate(plan.candidates):
            check(len(c.T_W_C.matrix) == 16, f"PlanNext: candidate {i} has "
                  f"{len(c.T_W_C.matrix)} matrix values")
        check(plan.scene_version == 1, f"PlanNext: scene_version {plan.scene_version} != 1")
        print(f"PlanNext: {n} candidates, choice {plan.choice} "
              f"(gain {plan.candidates[plan.choice].gain:.4g}), {plan.total_ms:.0f} ms")

        # Detect in the table frame.
        det = stub.Detect(pb.DetectRequest(scene_id="py-client", frame=pb.GRASP_FRAME_TABLE),
                          timeout=RPC_TIMEOUT_S)
        scores = [g.score for g in det.grasps]
        for i, g in enumerate(det.grasps):
            check(len(g.rotation) == 9, f"Detect: grasp {i} has {len(g.rotation)} rotation values")
            check(len(g.translation) == 3,
                  f"Detect: grasp {i} has {len(g.translation)} translation values")
            check(0.0 <= g.score <= 1.5, f"Detect: grasp {i} score {g.score} not in [0, 1.5]")
        check(all(a >= b for a, b in zip(scores, scores[1:])),
              f"Detect: scores not sorted highest first: {scores[:10]}")
        check(det.scene_version == 1, f"Detect: scene_version {det.scene_version} != 1")
        print(f"Detect: {len(det.grasps)} grasps from {det.seeds} seeds"
              + (f", best score {scores[0]:.3f}" if scores else "") + f", {det.total_ms:.0f} ms")

        # A bad request: a 15-value T_W_C. It fails and changes nothing.
        bad = pb.ObserveRequest()
        bad.CopyFrom(observe)
        del bad.T_W_C.matrix[-1]
        check(len(bad.T_W_C.matrix) == 15, "test bug: the bad pose should have 15 values")
        err = expect_error(lambda: stub.Observe(bad, timeout=RPC_TIMEOUT_S),
                           grpc.StatusCode.INVALID_ARGUMENT, "T_W_C", "Observe with 15 T_W_C values")
        print(f"Observe with 15 T_W_C values: INVALID_ARGUMENT: {err.details()}")
        info = stub.GetScene(pb.GetSceneRequest(scene_id="py-client"), timeout=RPC_TIMEOUT_S)
        check(info.num_views == 1, f"GetScene after the bad Observe: num_views {info.num_views}")

        # An unknown scene.
        err = expect_error(lambda: stub.GetScene(pb.GetSceneRequest(scene_id="no-such-scene"),
                                                 timeout=RPC_TIMEOUT_S),
                           grpc.StatusCode.NOT_FOUND, None, "GetScene of an unknown scene")
        print(f"GetScene of an unknown scene: NOT_FOUND: {err.details()}")
        unknown_observe = pb.ObserveRequest()
        unknown_observe.CopyFrom(observe)
        unknown_observe.scene_id = "no-such-scene"
        expect_error(lambda: stub.Observe(unknown_observe, timeout=RPC_TIMEOUT_S),
                     grpc.StatusCode.NOT_FOUND, None, "Observe of an unknown scene")

        # Server reflection lists the service (a generic call: the reflection protos are not
        # shipped; ServerReflectionRequest{list_services: ""} is field 7, an empty string).
        reflect = channel.stream_stream(
            "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
            request_serializer=lambda b: b, response_deserializer=lambda b: b)
        replies = list(reflect(iter([b"\x3a\x00"]), timeout=RPC_TIMEOUT_S))
        check(len(replies) == 1 and b"ngf.v1.Ngf" in replies[0],
              f"reflection did not list ngf.v1.Ngf: {replies!r}")
        print("reflection lists ngf.v1.Ngf")
        server.check_alive()
    finally:
        channel.close()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--server", required=True, help="the ngf-server binary")
    parser.add_argument("--proto-dir", required=True,
                        help="the folder holding ngf/v1/ngf.proto (the repository's proto/)")
    args = parser.parse_args()
    start = time.monotonic()
    workdir = tempfile.mkdtemp(prefix="ngf-python-client-")
    server = None
    try:
        stubs_dir = os.path.join(workdir, "stubs")
        os.makedirs(stubs_dir)
        generator = generate_stubs(os.path.abspath(args.proto_dir), stubs_dir)
        pb, pb_grpc = import_stubs(stubs_dir)
        print(f"stubs generated with {generator} (grpcio {grpc.__version__}, "
              f"python {sys.version.split()[0]} at {sys.executable})")
        server = Server(os.path.abspath(args.server), workdir)
        run(args, pb, pb_grpc, server)
    except TestFailure as e:
        print(f"FAIL: {e}", file=sys.stderr)
        if server is not None and server.proc.poll() is None:
            err = server.stderr_text().strip()
            if err:
                print(f"--- ngf-server stderr ---\n{err}", file=sys.stderr)
        return 1
    except grpc.RpcError as e:
        print(f"FAIL: unexpected RPC error {e.code().name}: {e.details()}", file=sys.stderr)
        if server is not None:
            print(f"--- ngf-server stderr ---\n{server.stderr_text()}", file=sys.stderr)
        return 1
    finally:
        if server is not None:
            server.stop()
        shutil.rmtree(workdir, ignore_errors=True)
    print(f"PASS ({time.monotonic() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
