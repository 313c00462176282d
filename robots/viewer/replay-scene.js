/* The replay player's scene: the three.js world of one replay (the robot, its
 * path, the scene's items, the grid), its camera, its colours and its drawing
 * (one part of the player: see replay.js).
 */
// Colours by name, for a light and for a dark page.
const PALETTES = {
  light: {
    background: "#ffffff", text: "#1f2328", link: "#30363d", joint: "#2f6fdf",
    tool: "#9a6700", grid: "#d0d7de", grid_major: "#afb8c1", path: "#8c959f",
    axes: ["#d1242f", "#1a7f37", "#0969da"],
    orange: "#e16f24", red: "#cf222e", green: "#1a7f37", blue: "#0969da",
    purple: "#8250df", grey: "#6e7781",
  },
  dark: {
    background: "#16191f", text: "#e6edf3", link: "#c9d1d9", joint: "#6ea8fe",
    tool: "#e3b341", grid: "#30363d", grid_major: "#484f58", path: "#8b949e",
    axes: ["#ff7b72", "#56d364", "#79c0ff"],
    orange: "#ffa657", red: "#ff7b72", green: "#56d364", blue: "#79c0ff",
    purple: "#d2a8ff", grey: "#8b949e",
  },
};

function colour(palette, name) {
  return palette[name] || name;
}

// What this browser's WebGL is, asked once of one small context: a context
// costs tens of milliseconds in software WebGL, and a page has many replays.
// Software WebGL (SwiftShader, llvmpipe) pays for multisampling on the CPU,
// several milliseconds a frame (book/performance.md): draw without it there.
let webgl = null;
function webglProbe() {
  if (webgl === null) {
    const canvas = document.createElement("canvas");
    const gl = canvas.getContext("webgl2") || canvas.getContext("webgl");
    const info = gl && gl.getExtension("WEBGL_debug_renderer_info");
    const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
    webgl = {available: Boolean(gl), software: /swiftshader|llvmpipe|softpipe|software/i.test(name)};
    gl?.getExtension("WEBGL_lose_context")?.loseContext();   // the probe's context is not kept
  }
  return webgl;
}

// One builder for each kind of robots/replay.py's scene types.
const BUILDERS = {
  target(scene, item) {
    const marker = new T.Mesh(new T.SphereGeometry(scene.data.sizes.marker, 16, 12),
                              scene.themedMaterial(T.MeshLambertMaterial, item.color));
    marker.position.set(...item.at);
    scene.world.add(marker);
  },
  plane(scene, item) {
    const geometry = new T.PlaneGeometry(item.size[0], item.size[1]);
    const basis = new T.Matrix4().makeBasis(new T.Vector3(...item.u), new T.Vector3(...item.v),
                                             new T.Vector3(...item.normal));
    const group = new T.Group();
    group.add(new T.Mesh(geometry, scene.translucent(item.color, 0.22)));
    group.add(scene.outline(geometry, item.color));
    group.quaternion.setFromRotationMatrix(basis);
    group.position.set(...item.centre);
    scene.world.add(group);
    if (item.normal_length > 0) {   // the normal, towards the allowed side
      const end = item.centre.map((x, k) => x + item.normal_length * item.normal[k]);
      scene.addSegment(item.centre, end, item.color);
    }
  },
  box(scene, item) {
    const geometry = new T.BoxGeometry(...item.size);
    const group = new T.Group();
    group.add(new T.Mesh(geometry, scene.translucent(item.color, 0.15)));
    group.add(scene.outline(geometry, item.color));
    group.position.set(...item.centre);
    scene.world.add(group);
  },
  sphere(scene, item) {
    const sphere = new T.Mesh(new T.SphereGeometry(item.radius, 32, 16),
                              scene.translucent(item.color, 0.28));
    sphere.position.set(...item.centre);
    scene.world.add(sphere);
    const size = Math.min(item.radius * 0.15, scene.data.sizes.marker * 0.5);
    const centre = new T.Mesh(new T.SphereGeometry(size, 8, 6),
                              scene.themedMaterial(T.MeshLambertMaterial, item.color));
    centre.position.set(...item.centre);
    scene.world.add(centre);
  },
  segment(scene, item) {
    scene.addSegment(item.start, item.end, item.color);
  },
};

// The world, the camera and the renderer of one replay, drawn into `parent`.
class Scene {
  constructor(player, parent) {
    const data = this.data = player.data;
    this.player = player;
    this.poseCount = data.pose_count;
    // Throws where WebGL is unavailable: the player then says so (replay.js).
    this.renderer = new T.WebGLRenderer({antialias: !webglProbe().software, preserveDrawingBuffer: true});
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.canvas = this.renderer.domElement;
    this.canvas.classList.add("dq8-replay-canvas");
    parent.appendChild(this.canvas);    // drawn only once compiled (compile)
    this.view = parent;
    this.labels = element("div", {class: "dq8-replay-labels", "aria-hidden": "true"}, parent);
    if (data.title) {
      this.title = element("div", {class: "dq8-replay-title", "aria-hidden": "true", text: data.title}, parent);
    }
    this.build();
    this.setUpCamera();
  }

  build() {
    const data = this.data, sizes = data.sizes;
    this.world = new T.Scene();
    this.world.add(new T.HemisphereLight(0xffffff, 0x667788, 2.0));
    const sun = new T.DirectionalLight(0xffffff, 1.6);
    sun.position.set(1, -2, 4);
    this.world.add(sun);
    this.themed = [];   // [material, palette name]

    // The robot: a link between consecutive frames, a cylinder on each joint
    // axis (the frame's z axis), red/green/blue axes on every frame. Few
    // draw calls, each instanced or merged: in software WebGL every call
    // costs (book/performance.md).
    const linkGeometry = new T.CylinderGeometry(1, 1, 1, 12);
    linkGeometry.rotateX(Math.PI / 2);   // along z, from z = -0.5 to 0.5
    const instanced = (geometry, colourName, count) => {
      const mesh = new T.InstancedMesh(geometry, this.themedMaterial(T.MeshLambertMaterial, colourName), count);
      mesh.frustumCulled = false;        // its instances move
      this.world.add(mesh);
      return mesh;
    };
    const linkCount = this.poseCount - 1 - (data.tool ? 1 : 0);
    this.links = instanced(linkGeometry, "link", linkCount);
    this.tool = data.tool ? instanced(linkGeometry, "tool", 1) : null;
    const jointGeometry = new T.CylinderGeometry(sizes.joint_radius, sizes.joint_radius,
                                                 sizes.joint_height, 24);
    jointGeometry.rotateX(Math.PI / 2);
    this.joints = instanced(jointGeometry, "joint", data.joint_poses.length);
    // Every frame's three axes as one set of segments, coloured per vertex.
    const axes = new T.BufferGeometry();
    this.axisPositions = new T.Float32BufferAttribute(new Float32Array(this.poseCount * 18), 3);
    this.axisColours = new T.Float32BufferAttribute(new Float32Array(this.poseCount * 18), 3);
    axes.setAttribute("position", this.axisPositions);
    axes.setAttribute("color", this.axisColours);
    const axisLines = new T.LineSegments(axes, new T.LineBasicMaterial({vertexColors: true}));
    axisLines.frustumCulled = false;
    this.world.add(axisLines);

    // The tip's path, at every stored sample (of the run shown).
    const path = new T.BufferGeometry();
    this.pathPositions = new T.Float32BufferAttribute(new Float32Array(this.player.runs[0].path.length), 3);
    path.setAttribute("position", this.pathPositions);
    const pathLine = new T.Line(path, this.themedMaterial(T.LineBasicMaterial, "path"));
    pathLine.frustumCulled = false;      // its points change with the run
    this.world.add(pathLine);

    this.labelItems = [];
    for (const item of data.scene) {
      BUILDERS[item.kind](this, item);
      if (item.label) this.addLabel(item.label, item.label_at, item.color);
    }
    this.addGrid();
  }

  themedMaterial(Kind, name, options) {
    const material = new Kind(options || {});
    this.themed.push([material, name]);
    return material;
  }

  addLabel(text, position, colourName) {
    const span = element("span", {text}, this.labels);
    this.labelItems.push({span, position: new T.Vector3(...position), colourName, shown: ""});
  }

  translucent(colourName, opacity) {
    return this.themedMaterial(T.MeshBasicMaterial, colourName,
      {transparent: true, opacity, side: T.DoubleSide, depthWrite: false});
  }

  outline(geometry, colourName) {
    return new T.LineSegments(new T.EdgesGeometry(geometry),
                              this.themedMaterial(T.LineBasicMaterial, colourName));
  }

  addSegment(start, end, colourName) {
    const geometry = new T.BufferGeometry();
    geometry.setAttribute("position", new T.Float32BufferAttribute([...start, ...end], 3));
    this.world.add(new T.LineSegments(geometry, this.themedMaterial(T.LineBasicMaterial, colourName)));
  }

  addGrid() {
    // A square grid in the plane z = grid_z, one line every grid_step metres.
    const grid = this.data.grid, lines = [];
    for (let x = grid.min[0]; x <= grid.max[0] + 1e-9; x += grid.step) {
      lines.push(x, grid.min[1], grid.z, x, grid.max[1], grid.z);
    }
    for (let y = grid.min[1]; y <= grid.max[1] + 1e-9; y += grid.step) {
      lines.push(grid.min[0], y, grid.z, grid.max[0], y, grid.z);
    }
    const geometry = new T.BufferGeometry();
    geometry.setAttribute("position", new T.Float32BufferAttribute(lines, 3));
    this.world.add(new T.LineSegments(geometry, this.themedMaterial(T.LineBasicMaterial, "grid")));
  }

  // The default view comes with the data (robots/replay.py, "view"); the
  // reader's controls move it (replay-input.js).
  setUpCamera() {
    const view = this.data.view;
    if (view.projection === "perspective") {
      this.camera = new T.PerspectiveCamera(view.fov, 4 / 3, view.near, view.far);
    } else {
      this.halfHeight = view.half_height;
      this.camera = new T.OrthographicCamera(-1, 1, 1, -1, view.near, view.far);
    }
    this.camera.up.set(0, 0, 1);
    this.home = {centre: new T.Vector3(...view.target), position: new T.Vector3(...view.position)};
  }

  applyTheme(root) {
    const dark = pageIsDark();
    this.palette = PALETTES[dark ? "dark" : "light"];
    const p = this.palette;
    this.renderer.setClearColor(new T.Color(p.background), 1);
    for (const [material, name] of this.themed) material.color = new T.Color(colour(p, name));
    const colours = p.axes.map((value) => new T.Color(value));
    for (let v = 0; v < this.poseCount * 6; v++) {
      const c = colours[Math.floor(v / 2) % 3];
      this.axisColours.array.set([c.r, c.g, c.b], 3 * v);
    }
    this.axisColours.needsUpdate = true;
    root.style.setProperty("--dq8-replay-border", dark ? "#484f58" : "#d0d7de");
    root.dataset.palette = dark ? "dark" : "light";
    for (const item of this.labelItems) item.span.style.color = colour(p, item.colourName);
    if (this.title) this.title.style.color = p.text;
  }

  showPath(path) {
    this.pathPositions.array.set(path);
    this.pathPositions.needsUpdate = true;
  }

  // The robot at one frame of the poses of the run shown.
  pose(poses, frame) {
    const base = frame * this.poseCount * 7, P = poses;
    const position = (i) => new T.Vector3(P[base + 7 * i], P[base + 7 * i + 1], P[base + 7 * i + 2]);
    const rotation = (i) => new T.Quaternion(P[base + 7 * i + 4], P[base + 7 * i + 5],
                                             P[base + 7 * i + 6], P[base + 7 * i + 3]).normalize();
    const matrix = new T.Matrix4(), one = new T.Vector3(1, 1, 1), L = this.data.sizes.frame_length;
    this.data.joint_poses.forEach((pose, k) => {
      this.joints.setMatrixAt(k, matrix.compose(position(pose), rotation(pose), one));
    });
    const z = new T.Vector3(0, 0, 1), none = new T.Vector3(0, 0, 0);
    for (let i = 0; i + 1 < this.poseCount; i++) {
      const isTool = this.tool && i + 2 === this.poseCount;
      const a = position(i), b = position(i + 1), along = b.clone().sub(a), length = along.length();
      const radius = isTool ? this.data.sizes.tool_radius : this.data.sizes.link_radius;
      if (length > 1e-9) {
        matrix.compose(a.add(b).multiplyScalar(0.5),
                       new T.Quaternion().setFromUnitVectors(z, along.divideScalar(length)),
                       new T.Vector3(radius, radius, length));
      } else {
        matrix.compose(a, new T.Quaternion(), none);     // two poses at one place: no link
      }
      (isTool ? this.tool : this.links).setMatrixAt(isTool ? 0 : i, matrix);
    }
    const axes = this.axisPositions.array;
    for (let i = 0; i < this.poseCount; i++) {
      const origin = position(i), turn = rotation(i);
      for (let k = 0; k < 3; k++) {
        const tip = new T.Vector3(k === 0 ? L : 0, k === 1 ? L : 0, k === 2 ? L : 0)
          .applyQuaternion(turn).add(origin);
        axes.set([origin.x, origin.y, origin.z, tip.x, tip.y, tip.z], 18 * i + 6 * k);
      }
    }
    for (const mesh of [this.joints, this.links, this.tool]) if (mesh) mesh.instanceMatrix.needsUpdate = true;
    this.axisPositions.needsUpdate = true;
  }

  resize() {
    const width = Math.max(1, this.view.clientWidth), height = Math.max(1, this.view.clientHeight);
    this.viewSize = [width, height];       // read here only, not at every frame
    this.renderer.setSize(width, height, false);
    const aspect = width / height;
    if (this.camera.isOrthographicCamera) {
      const h = this.halfHeight;
      Object.assign(this.camera, {left: -h * aspect, right: h * aspect, top: h, bottom: -h});
    } else {
      this.camera.aspect = aspect;
    }
    this.camera.updateProjectionMatrix();
  }

  // The shaders compiled in the background where the browser can
  // (KHR_parallel_shader_compile): the first frame then does not hold the
  // page for their compilation (about 0.15 s in software WebGL).
  async compile() {
    await this.renderer.compileAsync(this.world, this.camera);
    // A first frame drawn out of the page, waited for without blocking:
    // software WebGL prepares its pipeline at the first draw, and the page
    // would wait for it (about 0.2 s) when it shows the frame.
    const gl = this.renderer.getContext();
    if (!gl.fenceSync) return;
    const canvas = this.canvas, after = canvas.nextSibling;
    canvas.remove();
    this.renderer.render(this.world, this.camera);
    const sync = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
    gl.flush();
    while (!gl.isContextLost() && gl.getSyncParameter(sync, gl.SYNC_STATUS) !== gl.SIGNALED) {
      await new Promise((resolve) => setTimeout(resolve, 10));
    }
    gl.deleteSync(sync);
    this.view.insertBefore(canvas, after);
  }

  render() {
    this.renderer.render(this.world, this.camera);
    const [width, height] = this.viewSize;
    for (const item of this.labelItems) {
      const p = item.position.clone().project(this.camera);
      const visible = Math.abs(p.x) <= 1 && Math.abs(p.y) <= 1 && p.z <= 1;
      // Written only when it moved: a style change costs the whole page a
      // layout and a paint (book/performance.md).
      const shown = visible ? `${((p.x + 1) / 2 * width).toFixed(1)},${((1 - p.y) / 2 * height).toFixed(1)}` : "";
      if (shown === item.shown) continue;
      item.shown = shown;
      item.span.style.display = visible ? "" : "none";
      if (!visible) continue;
      const [left, top] = shown.split(",");
      item.span.style.left = `${left}px`;
      item.span.style.top = `${top}px`;
    }
  }
}
