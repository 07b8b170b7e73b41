// The part of three.js the page uses (viewer.js imports 'three' as these names only).
// scripts/install-deps.sh bundles it with esbuild, tree-shaken and minified, into
// viewer/build/three.bundle.js, which `cmg view` inlines (docs/viewer.md).
export {
  Box3, BufferAttribute, BufferGeometry, Color, DoubleSide, Group, Line, LineBasicMaterial, LineSegments,
  MathUtils, Matrix4, Mesh, PerspectiveCamera, Points, PointsMaterial, Quaternion, RawShaderMaterial,
  Scene, Sphere, Vector3, WebGLRenderer,
} from 'three';
