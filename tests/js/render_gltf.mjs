// Loads /model.glb with three.js's GLTFLoader and draws it once with the camera and light of
// /params.json, then POSTs the canvas as PNG to /result (any failure: its text to /error).
//
// The picture is lit as semisharp's shaded mode (shaders/surface.frag) lights its own:
// colour = MATERIAL (0.16 + 0.78 max(N.L, 0)) + 0.30 max(N.H, 0)^48, written without colour
// management.  three.js's MeshPhongMaterial gives MATERIAL (ambient / pi + intensity / pi N.L)
// + intensity N.L F (shininess / 2 + 1) / (4 pi) (N.H)^shininess, so: ambient 0.16 pi, light
// 0.78 pi, shininess 48 and a specular colour that makes the highlight's peak 0.30 (F is the
// specular colour where the light is near the eye, as here; N.L at the peak is params.peak_nl).
// The model's own material is replaced by that one; its geometry (positions, normals, indices)
// is drawn as loaded.
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";

async function report(path, body) {
    await fetch(path, { method: "POST", body });
}

async function main() {
    const params = await (await fetch("/params.json")).json();
    const [w, h] = params.size;
    THREE.ColorManagement.enabled = false;          // colours as given, as semisharp writes them
    const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(1);
    renderer.setSize(w, h);
    renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
    renderer.toneMapping = THREE.NoToneMapping;
    renderer.setClearColor(new THREE.Color(...params.background), 1.0);
    document.body.appendChild(renderer.domElement);

    const camera = new THREE.PerspectiveCamera(params.fov_y, w / h, params.near, params.far);
    camera.position.set(...params.eye);
    camera.up.set(...params.up);
    camera.lookAt(...params.target);

    const scene = new THREE.Scene();
    const light = new THREE.DirectionalLight(0xffffff, 0.78 * Math.PI);
    light.position.set(...params.light_direction);  // world space, towards the light
    scene.add(light, light.target);
    scene.add(new THREE.AmbientLight(0xffffff, 0.16 * Math.PI));

    const spec = 0.30 / (0.78 * 25 * 0.25 * params.peak_nl);
    const material = new THREE.MeshPhongMaterial({
        color: new THREE.Color(...params.material), specular: new THREE.Color(spec, spec, spec),
        shininess: 48, side: THREE.DoubleSide });
    const gltf = await new GLTFLoader().loadAsync("/model.glb");
    let meshes = 0;
    gltf.scene.traverse((o) => { if (o.isMesh) { o.material = material; meshes += 1; } });
    if (meshes === 0) throw new Error("the glTF file has no mesh");
    scene.add(gltf.scene);
    renderer.render(scene, camera);
    const blob = await new Promise((resolve) => renderer.domElement.toBlob(resolve, "image/png"));
    await report("/result", blob);
}

main().catch((err) => report("/error", String(err && err.stack || err)));
