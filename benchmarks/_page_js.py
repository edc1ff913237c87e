"""Scripts the benchmarks run in the page (three.js state through viser's
`window.__viserMutable`); the browser tests use them too."""

WATCH = """(name) => {
  window.__seen = [];
  let last = null;
  const tick = () => {
    const o = window.__viserMutable.nodeRefFromName[name];
    if (o) {
      const x = o.position.x;
      if (last !== null && x !== last)
        window.__seen.push([x, performance.timeOrigin + performance.now()]);
      last = x;
    }
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}"""
PROJECT = """(name) => {
  const m = window.__viserMutable;
  const o = m && m.nodeRefFromName[name];
  if (!o || !m.camera || !m.canvas) return null;
  o.updateWorldMatrix(true, false);
  const v = o.getWorldPosition(o.position.clone()).project(m.camera);
  const r = m.canvas.getBoundingClientRect();
  return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
}"""
WORLD_TO_SCREEN = """([x, y, z]) => {
  const m = window.__viserMutable;
  const root = m.nodeRefFromName[''] || m.scene;
  const v = root.localToWorld(m.camera.position.clone().set(x, y, z)).project(m.camera);
  const r = m.canvas.getBoundingClientRect();
  return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
}"""
READY = """(names) => {
  const m = window.__viserMutable;
  if (!m || !m.canvas || !m.camera) return false;
  for (const n of names) if (m.nodeRefFromName[n] === undefined) return false;
  return getComputedStyle(m.canvas).opacity === '1';
}"""
# Stop drawing the named nodes and their children (every frame: viser makes new
# materials as nodes change) but keep them in the scene: they still take messages,
# drags and hits, so what is saved is their drawing alone.
HIDE_DRAWING = """(names) => {
  const m = window.__viserMutable;
  const hide = () => {
    for (const [name, o] of Object.entries(m.nodeRefFromName)) {
      if (!o || !names.some((n) => name === n || name.startsWith(n + '/'))) continue;
      o.traverse((c) => {
        if (c.material) [].concat(c.material).forEach((x) => { x.visible = false; });
      });
    }
    requestAnimationFrame(hide);
  };
  hide();
}"""
