"""The lowest floor above errors and validation: files in and out (atomic writes, JSON
without NaN, CSV tables, images), where the real data lives, and the inputs of real
flights (pose tables, PX4 logs, photo tags, the frames of folders and videos)."""

from seacam.io.atomic import atomic_write_bytes, atomic_write_text, check_writable
from seacam.io.data import DATA_ENV, data_dir
from seacam.io.images import read_image
from seacam.io.jsonfile import dumps_json, to_jsonable
from seacam.io.tables import csv_text, read_csv_rows
from seacam.io.poses import Pose, PoseTable, read_pose_table
from seacam.io.frames import Frame, collect_frames
from seacam.io.ulog import read_ulog_poses
from seacam.io.exif import read_photo_pose, read_photo_poses

__all__ = ["atomic_write_bytes", "atomic_write_text", "check_writable", "DATA_ENV", "data_dir", "read_image",
           "dumps_json", "to_jsonable", "csv_text", "read_csv_rows",
           "Pose", "PoseTable", "read_pose_table", "Frame", "collect_frames", "read_ulog_poses", "read_photo_pose",
           "read_photo_poses"]
