# Run by the rig-output test inside Blender (blender -b --factory-startup --python THIS -- IN.bvh
# OUT.json): imports a BVH with Blender's own importer and writes every bone's name, parent and
# head position (armature space, Blender's Z-up axes, file units) at every frame.
import builtins
import json
import sys

import bpy
import io_anim_bvh.import_bvh as importer

# Debian 12's Blender 3.4 importer opens files with mode 'rU', which its Python 3.11 refuses.
_open = builtins.open
importer.open = lambda path, mode="r", *args, **kw: _open(path, mode.replace("U", ""), *args, **kw)

path, out = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.import_anim.bvh(filepath=path, global_scale=1.0, rotate_mode="NATIVE", axis_forward="-Z", axis_up="Y", use_fps_scale=False,
                        update_scene_fps=True)
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
scene = bpy.context.scene
first, last = (int(x) for x in arm.animation_data.action.frame_range)
result = {
    "bones": [b.name for b in arm.data.bones],
    "parents": [b.parent.name if b.parent else "" for b in arm.data.bones],
    "fps": scene.render.fps / scene.render.fps_base,
    "frames": last - first + 1,
    "heads": [],
}
for f in range(first, last + 1):
    scene.frame_set(f)
    result["heads"].append([list(arm.matrix_world @ pb.head) for pb in arm.pose.bones])
with open(out, "w") as fh:
    json.dump(result, fh)
