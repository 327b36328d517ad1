"""The render stage: what makes a baked jump worth showing, written into the scene.

    camera = set_up_stage(context, view="TOWARDS_LIGHT", engine="BLENDER_WORKBENCH")
    bpy.ops.render.render(write_still=True)     # the scene renders as it is

A checker floor (10 cm tiles, so that a jump's length reads against it),
the bodies' contact shadow straight below them (so that a jump's height
reads as the gap between frog and shadow; a geometry-nodes projection, cheap
in every engine), a sun (soft shadows in EEVEE and Cycles), a glowing marker
where the light source stands, a sky-coloured world, a camera (the scene's
camera: by default keyed at every frame to follow the head's path, smoothed,
the frog a good part of the picture; or a still one framing the whole path)
and a small stamp of time and fitness. Colours are object colours, which
Workbench shows directly (shading by object colour) and every material here
reads (Object Info > Color), so the muscles' baked colour (grey at rest, red
or blue as they pull) shows in either engine.

Everything but the camera lives in the collection `frog_stage` and is rebuilt
on each call, so setting up twice leaves one stage; the camera is the scene's
own (`ensure_camera` gives every scene the add-on makes one, so that F12
renders it). The frog's own objects only get the stage's material when they
have none.
"""

import math

import bmesh
import bpy
import mathutils
import numpy as np

from .blender_to_core import frog_objects, metres_per_unit
from .core_to_blender import fill_fcurve, head_paths, object_fcurves

STAGE_COLLECTION = "frog_stage"
CAMERA_NAME = "frog_camera"
CAMERA_MARK = "frog_camera"  # custom property marking a scene's camera the add-on made
CAMERA_ACTION = "frog_camera:follow"
MARKER_NAME = "frog_light_marker"
SUN_NAME = "frog_sun"
SHADOW_NAME = "frog_contact_shadow"
WORLD_NAME = "frog_world"
MATERIAL_NAME = "frog_object_colour"
MARKER_MATERIAL_NAME = "frog_light_glow"
FLOOR_NAMES = ("frog_floor_light", "frog_floor_dark")

TILE_M = 0.1
FLOOR_COLOURS = ((0.8, 0.78, 0.72, 1.0), (0.6, 0.58, 0.54, 1.0))
SHADOW_COLOUR = (0.17, 0.16, 0.15, 1.0)
SHADOW_LIFT_M = 0.002  # above the floor, so that the two never fight for a pixel
SKY_COLOUR = (0.42, 0.55, 0.72)
MARKER_COLOUR = (1.0, 0.85, 0.25, 1.0)
MARKER_RADIUS_M = 0.1
MARGIN_M = 0.15  # about a frog's length around the head's path
RESOLUTION = (1280, 720)

# the follow camera: the picture's width at the frog, in frog lengths
FOLLOW_WIDTH_LENGTHS = 3.5
FOLLOW_SMOOTHING_S = 0.5  # the head's path averaged over this long: no jolt at each hop
# the light within this many frog lengths of the frog: the camera frames both
LIGHT_NEAR_LENGTHS = 8.0
FIELD_OF_VIEW_DEG = 40.0

FRAMINGS = (
    ("FOLLOW", "Follow the Frog",
     "The camera follows the head's baked path (smoothed), the frog filling a good part of"
     " the picture, the light's marker in view when it is near"),
    ("WHOLE_PATH", "Whole Path", "A still camera framing the whole path and the light"),
)

VIEWS = (
    ("TOWARDS_LIGHT", "Towards the Light",
     "From behind the frog's right, the light source ahead in the picture"),
    ("SIDE", "Side", "Orthographic, from the frog's right, like the paper's Fig. 3"),
    ("THREE_QUARTER", "Three-Quarter", "From the front right, above"),
)


def eevee_engine() -> str:
    """EEVEE's engine id: BLENDER_EEVEE_NEXT in Blender 4.2-4.5, BLENDER_EEVEE from 5.0."""
    return "BLENDER_EEVEE_NEXT" if bpy.app.version < (5, 0, 0) else "BLENDER_EEVEE"


def set_up_stage(context, view="TOWARDS_LIGHT", engine="BLENDER_WORKBENCH",
                 resolution=RESOLUTION, framing="FOLLOW"):
    """Build (or rebuild) the stage around the baked head path and make it the
    scene's way of rendering: engine, resolution (at the scene's fps), camera
    (following the frog, or framing the whole path: `framing`, FRAMINGS).
    Returns the camera. Needs a baked head path (core_to_blender.head_paths)."""
    scene = context.scene
    scale = metres_per_unit(scene)
    low, high = path_bounds(scene)
    lights = frog_objects(scene, "LIGHT")
    light = lights[0].matrix_world.translation.copy() if lights else None
    collection = stage_collection(scene)
    floor_low, floor_high = low.copy(), high.copy()
    if light is not None:
        for axis in range(2):
            floor_low[axis] = min(floor_low[axis], light[axis])
            floor_high[axis] = max(floor_high[axis], light[axis])
    # past the light and wide on both sides, so that no edge shows below the horizon
    build_floor(collection, floor_low - mathutils.Vector((1.0, 3.0, 0)) / scale,
                floor_high + mathutils.Vector((3.0, 3.0, 0)) / scale, TILE_M / scale)
    build_sun(collection)
    build_contact_shadow(collection, frog_objects(scene, "BODY"), SHADOW_LIFT_M / scale)
    if light is not None:
        build_marker(collection, light, MARKER_RADIUS_M / scale)
    set_world(scene)
    give_materials(scene)
    aspect = resolution[0] / resolution[1]
    camera = scene_camera(scene)
    if framing == "FOLLOW":
        follow_camera(scene, camera, light, view, aspect)
    else:
        if camera.animation_data is not None:
            camera.animation_data.action = None  # a still camera
        frame_camera(camera, low, high, light, view, aspect)
    scene.camera = camera
    set_render_settings(scene, engine, resolution)
    return camera


def scene_camera(scene):
    """The camera the add-on made for `scene` (its scene camera, marked), or
    a new one linked to the scene, made its camera. One a scene: the stage's
    collection may be shared, a camera's motion is its scene's."""
    camera = scene.camera
    if camera is None or not camera.get(CAMERA_MARK):
        camera = bpy.data.objects.new(CAMERA_NAME, bpy.data.cameras.new(CAMERA_NAME))
        camera[CAMERA_MARK] = True
        scene.collection.objects.link(camera)
        scene.camera = camera
    return camera


def ensure_camera(scene):
    """Give a scene with no camera one that frames its frog as it stands, so
    that F12 renders it (Render Jump later makes it follow the jump). A scene
    with a camera, or with no frog, is left alone."""
    if scene.camera is not None:
        return scene.camera
    bodies = frog_objects(scene, "BODY")
    if not bodies:
        return None
    centre, length = creature_extent(bodies)
    camera = scene_camera(scene)
    direction = view_direction("TOWARDS_LIGHT", forward_direction(scene, centre))
    aim_camera(camera, centre, direction, FOLLOW_WIDTH_LENGTHS * length, view="TOWARDS_LIGHT")
    camera.data.clip_start = 0.01 * length
    camera.data.clip_end = 1000.0 * length
    return camera


def creature_extent(bodies):
    """The centre of the bodies' box where they are now, and the frog's
    length (the box's longest side), in scene units."""
    corners = [body.matrix_world @ mathutils.Vector(corner)
               for body in bodies for corner in body.bound_box]
    low = mathutils.Vector([min(c[i] for c in corners) for i in range(3)])
    high = mathutils.Vector([max(c[i] for c in corners) for i in range(3)])
    return 0.5 * (low + high), max(high - low)


def forward_direction(scene, start):
    """Horizontal unit vector from `start` towards the frog's light (+x without one)."""
    lights = frog_objects(scene, "LIGHT")
    if lights:
        ahead = lights[0].matrix_world.translation - start
        ahead.z = 0.0
        if ahead.length > 1e-9:
            return ahead.normalized()
    return mathutils.Vector((1.0, 0.0, 0.0))


def view_direction(view, forward):
    """From the frog towards the camera, for a view (VIEWS): the frog faces
    `forward`, its right is forward x up."""
    up = mathutils.Vector((0.0, 0.0, 1.0))
    right = forward.cross(up)
    if view == "SIDE":
        return right
    if view == "THREE_QUARTER":
        return (0.6 * forward + 1.0 * right + 0.7 * up).normalized()
    return (-1.15 * forward + 0.95 * right + 0.62 * up).normalized()  # TOWARDS_LIGHT


def aim_camera(camera, look, direction, width, view):
    """Put the still camera where it sees `look` from `direction`, the picture
    `width` wide (scene units) at `look`."""
    location, rotation = camera_pose(look, direction, width, view)
    set_lens(camera.data, view, width)
    camera.rotation_mode = "QUATERNION"
    camera.location = location
    camera.rotation_quaternion = rotation


def set_lens(data, view, width):
    data.sensor_fit = "HORIZONTAL"
    if view == "SIDE":
        data.type = "ORTHO"
        data.ortho_scale = width
    else:
        data.type = "PERSP"
        data.angle = math.radians(FIELD_OF_VIEW_DEG)


def camera_pose(look, direction, width, view):
    """(location, rotation quaternion) of a camera seeing `look` from
    `direction`, `width` wide there."""
    if view == "SIDE":  # orthographic: the distance only keeps the frog in front
        distance = 4.0 * width
    else:
        distance = 0.5 * width / math.tan(0.5 * math.radians(FIELD_OF_VIEW_DEG))
    location = look + direction * distance
    rotation = (look - location).to_track_quat("-Z", "Y")
    return location, rotation


def head_track(scene):
    """The frames of the scene and, at each, the mean of its baked head
    paths (scene units): the path's samples spread over the frames."""
    frames = np.arange(scene.frame_start, scene.frame_end + 1, dtype=float)
    tracks = []
    for obj in head_paths(scene):
        points = np.array([tuple(obj.matrix_world @ mathutils.Vector(p.co[:3]))
                           for p in obj.data.splines[0].points])
        where = np.linspace(0.0, len(points) - 1.0, len(frames))
        samples = np.arange(len(points), dtype=float)
        tracks.append(np.stack([np.interp(where, samples, points[:, axis])
                                for axis in range(3)], axis=1))
    return frames, np.mean(tracks, axis=0)


def smoothed(track, window):
    """A moving average of `track` (F, 3) over `window` frames, the ends held."""
    window = max(1, int(window) | 1)  # odd: centred
    half = window // 2
    padded = np.concatenate([np.repeat(track[:1], half, axis=0), track,
                             np.repeat(track[-1:], half, axis=0)])
    kernel = np.ones(window) / window
    return np.stack([np.convolve(padded[:, axis], kernel, mode="valid")
                     for axis in range(track.shape[1])], axis=1)


def follow_camera(scene, camera, light, view, aspect):
    """Key the camera at every frame: it follows the head's path, smoothed
    over FOLLOW_SMOOTHING_S, the picture FOLLOW_WIDTH_LENGTHS frog lengths
    wide at the frog; when the light comes within LIGHT_NEAR_LENGTHS, the
    camera turns towards it and widens until both are in the picture."""
    frames, track = head_track(scene)
    saved_frame = scene.frame_current
    scene.frame_set(scene.frame_start)
    centre, length = creature_extent(frog_objects(scene, "BODY"))
    scene.frame_set(saved_frame)
    # the frog's middle, not its head, is what the picture centres
    track = track + (np.asarray(centre) - track[0])
    fps = scene.render.fps / scene.render.fps_base
    track = smoothed(track, FOLLOW_SMOOTHING_S * fps)
    base_width = FOLLOW_WIDTH_LENGTHS * length
    direction = view_direction(view, forward_direction(scene, mathutils.Vector(track[0])))
    locations, rotations, widths = [], [], []
    previous = None
    for point in track:
        look = mathutils.Vector(point)
        width = base_width
        if light is not None and view != "SIDE":  # from the side the light is in line
            gap = (light - look).length
            near = min(1.0, max(0.0, (LIGHT_NEAR_LENGTHS * length - gap) / (0.5 * length)))
            if near > 0.0:  # both in the picture: aim between them, wide enough for both
                look = look + 0.5 * near * (light - look)
                width = max(width, base_width + near * (1.6 * gap * max(1.0, 1.0 / aspect)))
        location, rotation = camera_pose(look, direction, width, view)
        if previous is not None and previous.dot(rotation) < 0.0:
            rotation = -rotation  # the nearer of q and -q: keys never spin the long way
        previous = rotation
        locations.append(tuple(location))
        rotations.append(tuple(rotation))
        widths.append(width)
    set_lens(camera.data, view, widths[0])
    camera.rotation_mode = "QUATERNION"
    fcurves = object_fcurves(camera, CAMERA_ACTION)
    locations, rotations = np.array(locations), np.array(rotations)
    for axis in range(3):
        fill_fcurve(fcurves, "location", axis, frames, locations[:, axis])
    for axis in range(4):
        fill_fcurve(fcurves, "rotation_quaternion", axis, frames, rotations[:, axis])
    camera.data.clip_start = 0.01 * length
    camera.data.clip_end = 1000.0 * max(max(widths), length)


def stage_collection(scene):
    """The stage's collection, emptied (its objects' data removed with them)."""
    collection = bpy.data.collections.get(STAGE_COLLECTION)
    if collection is None:
        collection = bpy.data.collections.new(STAGE_COLLECTION)
    if collection.name not in scene.collection.children:
        scene.collection.children.link(collection)
    for obj in list(collection.objects):
        if obj.type == "CAMERA":
            continue  # kept: a camera a user adjusted keeps its data block and lens
        data = obj.data
        bpy.data.objects.remove(obj)
        if isinstance(data, bpy.types.Mesh) and data.users == 0:
            bpy.data.meshes.remove(data)
        elif isinstance(data, bpy.types.Light) and data.users == 0:
            bpy.data.lights.remove(data)
    return collection


def path_bounds(scene):
    """The baked head paths' bounding box grown by a frog's length, in scene
    units, reaching down to the ground."""
    points = [obj.matrix_world @ mathutils.Vector(p.co[:3]) for obj in head_paths(scene)
              for p in obj.data.splines[0].points]
    margin = MARGIN_M / metres_per_unit(scene)
    low = mathutils.Vector([min(p[i] for p in points) - margin for i in range(3)])
    high = mathutils.Vector([max(p[i] for p in points) + margin for i in range(3)])
    low.z = min(low.z, 0.0)
    return low, high


def build_floor(collection, low, high, tile):
    """Two meshes of alternating square tiles at z = 0 (two objects, as each
    has one object colour)."""
    i0, i1 = math.floor(low.x / tile), math.ceil(high.x / tile)
    j0, j1 = math.floor(low.y / tile), math.ceil(high.y / tile)
    for parity, (name, colour) in enumerate(zip(FLOOR_NAMES, FLOOR_COLOURS, strict=True)):
        bm = bmesh.new()
        for i in range(i0, i1):
            for j in range(j0, j1):
                if (i + j) % 2 != parity:
                    continue
                corners = [bm.verts.new((x * tile, y * tile, 0.0))
                           for x, y in ((i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1))]
                bm.faces.new(corners)
        mesh = bpy.data.meshes.new(name)
        bm.to_mesh(mesh)
        bm.free()
        obj = bpy.data.objects.new(name, mesh)
        obj.color = colour
        collection.objects.link(obj)


def build_sun(collection):
    """A high sun from in front and to the right: soft shadows fall under the
    frog and a little behind, so a jump's height reads against the floor."""
    sun = bpy.data.lights.new(SUN_NAME, "SUN")
    sun.energy = 3.5
    sun.angle = math.radians(8.0)  # the sun's disc: soft shadow edges (EEVEE, Cycles)
    obj = bpy.data.objects.new(SUN_NAME, sun)
    obj.rotation_euler = (math.radians(25.0), math.radians(-20.0), math.radians(30.0))
    collection.objects.link(obj)


def build_contact_shadow(collection, bodies, lift):
    """One object whose geometry nodes flatten every body onto the floor,
    evaluated at each frame, so it follows the baked motion."""
    tree = bpy.data.node_groups.get(SHADOW_NAME)
    if tree is not None:
        bpy.data.node_groups.remove(tree)
    tree = bpy.data.node_groups.new(SHADOW_NAME, "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = tree.nodes, tree.links
    join = nodes.new("GeometryNodeJoinGeometry")
    for body in bodies:
        info = nodes.new("GeometryNodeObjectInfo")
        info.transform_space = "RELATIVE"
        info.inputs["Object"].default_value = body
        links.new(info.outputs["Geometry"], join.inputs["Geometry"])
    position = nodes.new("GeometryNodeInputPosition")
    flatten = nodes.new("ShaderNodeVectorMath")
    flatten.operation = "MULTIPLY_ADD"
    flatten.inputs[1].default_value = (1.0, 1.0, 0.0)
    flatten.inputs[2].default_value = (0.0, 0.0, lift)
    links.new(position.outputs["Position"], flatten.inputs[0])
    move = nodes.new("GeometryNodeSetPosition")
    links.new(join.outputs["Geometry"], move.inputs["Geometry"])
    links.new(flatten.outputs["Vector"], move.inputs["Position"])
    output = nodes.new("NodeGroupOutput")
    links.new(move.outputs["Geometry"], output.inputs["Geometry"])
    obj = bpy.data.objects.new(SHADOW_NAME, bpy.data.meshes.new(SHADOW_NAME))
    obj.color = SHADOW_COLOUR
    obj.modifiers.new(SHADOW_NAME, "NODES").node_group = tree
    obj.data.materials.append(material(MATERIAL_NAME))
    collection.objects.link(obj)


def build_marker(collection, position, radius):
    """A glowing sphere on a thin post at the light source."""
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=32, v_segments=16, radius=radius)
    bmesh.ops.translate(bm, verts=bm.verts, vec=position)
    post = bmesh.ops.create_cone(bm, cap_ends=True, segments=12, radius1=radius * 0.12,
                                 radius2=radius * 0.12, depth=max(position.z, radius))
    bmesh.ops.translate(bm, verts=post["verts"],
                        vec=(position.x, position.y, max(position.z, radius) / 2))
    mesh = bpy.data.meshes.new(MARKER_NAME)
    bm.to_mesh(mesh)
    bm.free()
    for polygon in mesh.polygons:
        polygon.use_smooth = True
    obj = bpy.data.objects.new(MARKER_NAME, mesh)
    obj.color = MARKER_COLOUR
    obj.data.materials.append(material(MARKER_MATERIAL_NAME, emission=4.0))
    collection.objects.link(obj)


def set_world(scene):
    world = bpy.data.worlds.get(WORLD_NAME) or bpy.data.worlds.new(WORLD_NAME)
    world.color = SKY_COLOUR  # Workbench's background
    if bpy.app.version < (5, 0, 0):
        world.use_nodes = True  # always on from Blender 5, which deprecates the switch
    background = next(n for n in world.node_tree.nodes if n.type == "BACKGROUND")
    background.inputs["Color"].default_value = (*SKY_COLOUR, 1.0)
    background.inputs["Strength"].default_value = 0.8
    scene.world = world


def material(name, emission=0.0):
    """A material whose colour is the object's colour (Object Info > Color)."""
    found = bpy.data.materials.get(name)
    if found is not None:
        return found
    made = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):
        made.use_nodes = True  # always on from Blender 5, which deprecates the switch
    nodes, links = made.node_tree.nodes, made.node_tree.links
    shader = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    info = nodes.new("ShaderNodeObjectInfo")
    links.new(info.outputs["Color"], shader.inputs["Base Color"])
    shader.inputs["Roughness"].default_value = 0.55
    if emission:
        links.new(info.outputs["Color"], shader.inputs["Emission Color"])
        shader.inputs["Emission Strength"].default_value = emission
    return made


def give_materials(scene):
    """The object-colour material for the floor and for every body and muscle
    that has no material of its own."""
    shared = material(MATERIAL_NAME)
    targets = [bpy.data.objects[name] for name in FLOOR_NAMES]
    targets += frog_objects(scene, "BODY") + frog_objects(scene, "MUSCLE") + head_paths(scene)
    for obj in targets:
        if obj.data is not None and not obj.data.materials:
            obj.data.materials.append(shared)


def frame_camera(camera, low, high, light, view, aspect):
    """The still camera framing the box (low, high), and for TOWARDS_LIGHT
    the light source too: the whole path."""
    data = camera.data
    centre = 0.5 * (low + high)
    size = high - low
    camera.rotation_mode = "XYZ"
    data.sensor_fit = "HORIZONTAL"
    if view == "SIDE":
        data.type = "ORTHO"
        data.ortho_scale = max(size.x, size.z * aspect) * 1.05
        camera.location = (centre.x, centre.y - 10.0 * max(size.x, size.z), centre.z)
        camera.rotation_euler = (math.radians(90.0), 0.0, 0.0)  # looking along +y
    elif view == "TOWARDS_LIGHT" and light is not None:
        data.type = "PERSP"
        # behind the frog's right and above, the path filling the near part
        # of the picture and the light marker far ahead on the floor
        reach = max(size.x, size.y, 2.0 * size.z)
        camera.location = centre + mathutils.Vector((-1.15, -0.95, 0.62)) * reach
        to_frog = (centre - camera.location).normalized()
        to_light = (light - camera.location).normalized()
        aim = (0.6 * to_frog + 0.4 * to_light).normalized()
        camera.rotation_euler = aim.to_track_quat("-Z", "Y").to_euler()
        half_angle = max(to_frog.angle(aim), to_light.angle(aim))
        spread = math.atan(0.5 * math.hypot(size.x, size.y) / (centre - camera.location).length)
        data.angle = min(math.radians(100.0), 2.0 * (half_angle + spread) * 1.1)
    else:
        data.type = "PERSP"
        data.lens = 35.0
        distance = 1.6 * max(size.x, size.y, size.z)
        camera.location = centre + mathutils.Vector((0.6, -1.0, 0.7)).normalized() * distance
        direction = centre - camera.location
        camera.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    data.clip_start = 0.001 * max(size)
    data.clip_end = 1000.0 * max(size)
    return camera


def set_render_settings(scene, engine, resolution):
    """The stage's way of rendering, kept in the scene so that F12 (or
    bpy.ops.render.render) gives the same picture."""
    render = scene.render
    render.engine = engine
    render.resolution_x, render.resolution_y = resolution
    render.resolution_percentage = 100
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.color_type = "OBJECT"
    shading.show_shadows = False  # Workbench's own shadows cost several times the frame
    shading.show_cavity = True
    shading.cavity_type = "WORLD"
    shading.show_object_outline = False
    scene.display.render_aa = "FXAA"  # a fifth of 8 samples' time, and smooth enough here
    scene.view_settings.view_transform = "Standard"  # object colours as they are
    # EEVEE and Cycles draw the sun's own shadows
    bpy.data.objects[SHADOW_NAME].hide_render = engine != "BLENDER_WORKBENCH"
    if engine == eevee_engine():
        scene.eevee.use_shadows = True
        scene.eevee.taa_render_samples = 32
    render.use_stamp = True
    for name in ("date", "time", "render_time", "frame", "frame_range", "memory",
                 "hostname", "camera", "lens", "scene", "marker", "filename",
                 "sequencer_strip"):
        setattr(render, f"use_stamp_{name}", False)
    render.use_stamp_time = True  # the frame's time, HH:MM:SS.FF
    render.use_stamp_note = True
    render.stamp_note_text = stamp_text(scene)
    render.stamp_font_size = max(8, resolution[1] // 40)
    render.stamp_background = (0.0, 0.0, 0.0, 0.45)


def stamp_text(scene):
    fitness = [obj["frog_fitness"] for obj in head_paths(scene) if "frog_fitness" in obj]
    mode = scene.frog_jump.control_mode
    if not fitness:
        return f"{mode} frog"
    shown = ", ".join(f"{value:.1f}" for value in fitness)
    return f"{mode} frog, fitness {shown} m (lower is better)"
