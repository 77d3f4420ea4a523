// misc3d's slices3d panel in a notebook: the picture arrives as raw RGBA bytes (no image
// encoding on the way) and is put on a canvas that scales with the cell.
function render({ model, el }) {
  const canvas = document.createElement("canvas");
  canvas.className = "misc3d-slices";
  canvas.style.cssText = "max-width:100%;height:auto;display:block;image-rendering:auto;";
  el.appendChild(canvas);
  globalThis.misc3dSlices = globalThis.misc3dSlices || [];
  const state = { canvas, draws: 0, lastMs: null };
  globalThis.misc3dSlices.push(state);
  const draw = () => {
    const t0 = performance.now();
    const w = model.get("width"), h = model.get("height");
    const buf = model.get("rgba");
    if (!buf || !w || !h) return;
    const bytes = new Uint8ClampedArray(buf.buffer, buf.byteOffset, buf.byteLength);
    if (bytes.length !== w * h * 4) return;
    if (canvas.width !== w) canvas.width = w;
    if (canvas.height !== h) canvas.height = h;
    canvas.getContext("2d").putImageData(new ImageData(bytes, w, h), 0, 0);
    state.draws++;
    state.lastMs = performance.now() - t0;
  };
  draw();
  model.on("change:rgba", draw);
  return () => {
    const i = globalThis.misc3dSlices.indexOf(state);
    if (i >= 0) globalThis.misc3dSlices.splice(i, 1);
  };
}
export default { render };
