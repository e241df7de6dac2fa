"""Our values as Spot's protos and back: poses, frame-tree snapshots, camera frames as image
responses. One module, used by both ends, so the client reads exactly what the server wrote."""

from __future__ import annotations

import numpy as np
from bosdyn.api import geometry_pb2, image_pb2
from bosdyn.client.frame_helpers import get_a_tform_b
from google.protobuf.timestamp_pb2 import Timestamp

from spotgrasp.geometry import Intrinsics, Pose
from spotgrasp.robot import CameraFrame, CameraName

ODOM, BODY, FLAT_BODY = "odom", "body", "flat_body"  # bosdyn.client.frame_helpers' names
DEPTH_SCALE = 1000.0  # depth image units per metre: ours are millimetres
# Our cameras as image sources (FACTS §7): Spot's front pair, and the arm's wrist camera that the
# simulator serves beside Spot's services (a real Kinova's comes from its own vision module).
SOURCES: dict[CameraName, tuple[str, str]] = {
    "spot_left": ("frontleft_fisheye_image", "frontleft_depth"),
    "spot_right": ("frontright_fisheye_image", "frontright_depth"),
    "wrist": ("wrist_color_image", "wrist_depth"),
}
SENSOR_FRAMES: dict[CameraName, tuple[str, str]] = {
    "spot_left": ("frontleft_fisheye", "frontleft"),
    "spot_right": ("frontright_fisheye", "frontright"),
    "wrist": ("wrist_color", "wrist_depth"),
}


def pose_proto(pose: Pose) -> geometry_pb2.SE3Pose:
    x, y, z, w = (float(v) for v in pose.quaternion)
    return geometry_pb2.SE3Pose(
        position=geometry_pb2.Vec3(
            x=float(pose.position[0]), y=float(pose.position[1]), z=float(pose.position[2])
        ),
        rotation=geometry_pb2.Quaternion(w=w, x=x, y=y, z=z),
    )


def pose_of(proto: geometry_pb2.SE3Pose) -> Pose:
    p, q = proto.position, proto.rotation
    return Pose((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))


def snapshot(poses: dict[str, Pose]) -> geometry_pb2.FrameTreeSnapshot:
    """A snapshot whose every frame hangs straight off odom (a valid tree: what the client asks
    for, odom -> frame, is then one edge, read back exactly as written)."""
    tree = geometry_pb2.FrameTreeSnapshot()
    tree.child_to_parent_edge_map[ODOM].SetInParent()
    for name, pose in poses.items():
        edge = tree.child_to_parent_edge_map[name]
        edge.parent_frame_name = ODOM
        edge.parent_tform_child.CopyFrom(pose_proto(pose))
    return tree


def odom_pose(tree: geometry_pb2.FrameTreeSnapshot, frame: str) -> Pose:
    """odom -> `frame` in a snapshot, through any tree (a real Spot's hangs frames off body)."""
    found = get_a_tform_b(tree, ODOM, frame)
    if found is None:
        raise ValueError(f"the snapshot has no frame '{frame}'")
    return pose_of(found.to_proto())


def timestamp(seconds: float) -> Timestamp:
    stamp = Timestamp()
    stamp.FromNanoseconds(int(round(seconds * 1e9)))
    return stamp


def _source(name: str, lens: Intrinsics, *, depth: bool) -> image_pb2.ImageSource:
    source = image_pb2.ImageSource(name=name, cols=lens.width, rows=lens.height)
    pinhole = image_pb2.ImageSource.PinholeModel.CameraIntrinsics(
        focal_length=geometry_pb2.Vec2(x=lens.fx, y=lens.fy),
        principal_point=geometry_pb2.Vec2(x=lens.cx, y=lens.cy),
    )
    if lens.model == "equidistant":  # Kannala-Brandt with no distortion terms
        source.kannala_brandt.intrinsics.pinhole_intrinsics.CopyFrom(pinhole)
    else:
        source.pinhole.intrinsics.CopyFrom(pinhole)
    if depth:
        source.depth_scale = DEPTH_SCALE
    return source


def _lens(source: image_pb2.ImageSource) -> Intrinsics:
    if source.HasField("kannala_brandt"):
        pinhole, model = source.kannala_brandt.intrinsics.pinhole_intrinsics, "equidistant"
    else:
        pinhole, model = source.pinhole.intrinsics, "pinhole"
    f, c = pinhole.focal_length, pinhole.principal_point
    return Intrinsics(source.cols, source.rows, f.x, f.y, c.x, c.y, model)


def frame_responses(frame: CameraFrame, acquired: float) -> list[image_pb2.ImageResponse]:
    """A frame as the image service answers for its two sources: the image, then the depth."""
    names, sensors = SOURCES[frame.camera], SENSOR_FRAMES[frame.camera]
    colour = frame.image.ndim == 3
    pixel = (
        image_pb2.Image.PIXEL_FORMAT_RGB_U8 if colour else image_pb2.Image.PIXEL_FORMAT_GREYSCALE_U8
    )
    parts = (
        (names[0], sensors[0], frame.image, frame.image_intrinsics, frame.image_pose, pixel, False),
        (
            names[1],
            sensors[1],
            frame.depth_mm,
            frame.depth_intrinsics,
            frame.depth_pose,
            image_pb2.Image.PIXEL_FORMAT_DEPTH_U16,
            True,
        ),
    )
    responses = []
    for name, sensor, data, lens, pose, pixel_format, depth in parts:
        data = np.ascontiguousarray(data)
        image = image_pb2.Image(
            cols=data.shape[1],
            rows=data.shape[0],
            data=data.tobytes(),
            format=image_pb2.Image.FORMAT_RAW,
            pixel_format=pixel_format,
        )
        shot = image_pb2.ImageCapture(
            acquisition_time=timestamp(acquired),
            transforms_snapshot=snapshot({sensor: pose}),
            frame_name_image_sensor=sensor,
            image=image,
        )
        responses.append(
            image_pb2.ImageResponse(
                shot=shot,
                source=_source(name, lens, depth=depth),
                status=image_pb2.ImageResponse.STATUS_OK,
            )
        )
    return responses


def _pixels(image: image_pb2.Image) -> np.ndarray:
    if image.format != image_pb2.Image.FORMAT_RAW:
        raise ValueError("only raw images are read (request PIXEL_FORMAT_* with FORMAT_RAW)")
    formats = {
        image_pb2.Image.PIXEL_FORMAT_GREYSCALE_U8: (np.uint8, ()),
        image_pb2.Image.PIXEL_FORMAT_RGB_U8: (np.uint8, (3,)),
        image_pb2.Image.PIXEL_FORMAT_DEPTH_U16: (np.uint16, ()),
    }
    dtype, channels = formats[image.pixel_format]
    return np.frombuffer(image.data, dtype=dtype).reshape(image.rows, image.cols, *channels).copy()


def frame_of(
    camera: CameraName, responses: list[image_pb2.ImageResponse], exposed_at: float
) -> CameraFrame:
    """A frame from the image and depth responses of one camera, dated `exposed_at` on the
    robot's clock."""
    image, depth = responses
    millimetres = _pixels(depth.shot.image).astype(np.float64) * (1000.0 / depth.source.depth_scale)
    return CameraFrame(
        camera=camera,
        time=exposed_at,
        image=_pixels(image.shot.image),
        depth_mm=np.round(millimetres).astype(np.uint16),
        image_intrinsics=_lens(image.source),
        depth_intrinsics=_lens(depth.source),
        image_pose=odom_pose(image.shot.transforms_snapshot, image.shot.frame_name_image_sensor),
        depth_pose=odom_pose(depth.shot.transforms_snapshot, depth.shot.frame_name_image_sensor),
    )
