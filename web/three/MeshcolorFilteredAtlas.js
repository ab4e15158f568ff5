// A three.js GLTFLoader plugin that draws glTF files exported by Meshcolor Studio with the
// same trilinear mesh-color filtering as its own renderer (shaders/mesh_atlas.wgsl), from the
// vendor extension MESHCOLOR_filtered_atlas (io/docs/export.md). Without the plugin the
// file's standard base-color texture (the viewer atlas) is what a viewer shows.
//
//   import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
//   import { MeshcolorFilteredAtlas } from "./MeshcolorFilteredAtlas.js";
//   const loader = new GLTFLoader().register((parser) => new MeshcolorFilteredAtlas(parser));
//
// What it does: for every primitive with the extension, it loads the runtime atlas levels
// (one texture per level, bilinear, no mipmaps, sRGB) and patches its material
// (MeshBasicMaterial or MeshStandardMaterial, through onBeforeCompile) so that the base color
// comes from the level-of-detail blend of two bilinear lookups: per vertex the consistent
// level of detail (log2 of the pixel footprint on the surface over the sample spacing, the
// footprint from the eye distance, the radians per pixel and the view angle of the normal,
// clamped at 1/8), interpolated, moving inside each face to the face's own sample spacing
// (_MESHCOLOR_LOD's z, by its barycentric weights from w); at level l the texel position scaled / 2^min(l, k) + offset
// from the 4D coordinate. The mesh's world matrix must be a rotation, translation and
// uniform scale (normals are transformed by its upper 3x3).

import { LinearFilter, MathUtils, SRGBColorSpace, Vector2 } from "three";

export const EXTENSION = "MESHCOLOR_filtered_atlas";

/** The GLSL that looks up level `l` (0 ..= count - 1) with constant sampler indices. */
function levelLookup(count) {
  const lines = [];
  for (let l = 0; l < count; l++) {
    lines.push(`  if ( l == ${l} ) return textureLod( mcLevel${l}, ( p + 0.5 ) / mcLevelSize[ ${l} ], 0.0 );`);
  }
  return `vec4 mcLevelTexel( int l, vec2 p ) {\n${lines.join("\n")}\n  return vec4( 1.0, 0.0, 1.0, 1.0 );\n}`;
}

export class MeshcolorFilteredAtlas {
  constructor(parser) {
    this.parser = parser;
    this.name = EXTENSION;
    /** Materials patched, after loading. */
    this.patched = 0;
  }

  async afterRoot(gltf) {
    const { parser } = this;
    const jobs = [];
    const patched = new Set();
    for (const [object, association] of parser.associations) {
      if (!object || !object.isMesh || association.meshes === undefined || association.primitives === undefined) continue;
      const prim = parser.json.meshes[association.meshes].primitives[association.primitives];
      const ext = prim && prim.extensions && prim.extensions[EXTENSION];
      if (!ext || !object.geometry.attributes._meshcolor_coord) continue;
      for (const material of [].concat(object.material)) {
        if (patched.has(material)) continue;
        patched.add(material);
        jobs.push(this.patch(material, ext));
      }
    }
    await Promise.all(jobs);
    this.patched = patched.size;
    const size = new Vector2();
    gltf.scene.traverse((mesh) => {
      if (!mesh.isMesh || ![].concat(mesh.material).some((m) => patched.has(m))) return;
      const before = mesh.onBeforeRender;
      mesh.onBeforeRender = function (renderer, scene, camera, geometry, material, group) {
        const uniforms = material.userData.meshcolor;
        if (uniforms) {
          renderer.getDrawingBufferSize(size);
          const fov = camera.isPerspectiveCamera ? MathUtils.degToRad(camera.fov) / camera.zoom : 0;
          uniforms.mcRadiansPerPixel.value = fov / Math.max(size.y, 1);
        }
        return before.call(this, renderer, scene, camera, geometry, material, group);
      };
    });
    gltf.userData.meshcolorFilteredAtlas = { materials: this.patched };
  }

  async patch(material, ext) {
    const levels = Array.isArray(ext.levels) ? ext.levels : [];
    const sizes = Array.isArray(ext.levelSizes) ? ext.levelSizes : [];
    if (levels.length === 0 || levels.length !== sizes.length || levels.length > 12) {
      throw new Error(`${EXTENSION}: ${levels.length} levels and ${sizes.length} sizes`);
    }
    const textures = await Promise.all(levels.map((i) => this.parser.getDependency("texture", i)));
    for (const t of textures) {
      t.colorSpace = SRGBColorSpace;
      t.generateMipmaps = false;
      t.minFilter = LinearFilter;
      t.magFilter = LinearFilter;
      t.needsUpdate = true;
    }
    const count = levels.length;
    const uniforms = {
      mcRadiansPerPixel: { value: 0 },
      mcTop: { value: count - 1 },
      mcLevelSize: { value: sizes.map(([w, h]) => new Vector2(w, h)) },
    };
    textures.forEach((t, l) => { uniforms[`mcLevel${l}`] = { value: t }; });
    material.userData.meshcolor = uniforms;
    material.customProgramCacheKey = () => `meshcolor-filtered-atlas-${count}`;
    material.onBeforeCompile = (shader) => {
      Object.assign(shader.uniforms, uniforms);
      shader.vertexShader = shader.vertexShader
        .replace("#include <common>", `#include <common>
attribute vec4 _meshcolor_coord;
attribute vec4 _meshcolor_lod;
uniform float mcRadiansPerPixel;
varying vec4 vMcCoord;
flat varying float vMcClass;
varying float vMcLod;
varying vec3 vMcBary;
varying vec2 vMcLogSpacing;`)
        .replace("#include <fog_vertex>", `#include <fog_vertex>
  {
    vec4 mcWorld = modelMatrix * vec4( position, 1.0 );
    vec3 mcNormal = normalize( mat3( modelMatrix ) * normal );
    vec3 mcToEye = cameraPosition - mcWorld.xyz;
    float mcDist = length( mcToEye );
    float mcCos = max( abs( dot( mcNormal, mcToEye ) ) / max( mcDist, 1e-30 ), 0.125 );
    float mcLogSpacing = log2( max( _meshcolor_lod.y, 1e-30 ) );
    vMcLod = log2( max( mcDist * mcRadiansPerPixel / mcCos, 1e-30 ) ) - mcLogSpacing;
    vMcLogSpacing = vec2( mcLogSpacing, log2( max( _meshcolor_lod.z, 1e-30 ) ) );
    vMcBary = vec3( float( _meshcolor_lod.w < 0.5 ), float( abs( _meshcolor_lod.w - 1.0 ) < 0.5 ), float( _meshcolor_lod.w > 1.5 ) );
    vMcCoord = _meshcolor_coord;
    vMcClass = _meshcolor_lod.x;
  }`);
      const samplers = textures.map((_, l) => `uniform sampler2D mcLevel${l};`).join("\n");
      shader.fragmentShader = shader.fragmentShader
        .replace("#include <common>", `#include <common>
${samplers}
uniform vec2 mcLevelSize[ ${count} ];
uniform float mcTop;
varying vec4 vMcCoord;
flat varying float vMcClass;
varying float vMcLod;
varying vec3 vMcBary;
varying vec2 vMcLogSpacing;
${levelLookup(count)}
vec4 mcBilinear( int l ) {
  float le = min( float( l ), vMcClass );
  return mcLevelTexel( l, vMcCoord.xy * exp2( -le ) + vMcCoord.zw );
}`)
        .replace("#include <map_fragment>", `{
    // Inside the face the spacing moves to the face's own (0 on its edges, 1 where every
    // barycentric weight is at least 1/12), as shaders/common.wgsl's level_of_detail.
    float mcOwn = clamp( 12.0 * min( vMcBary.x, min( vMcBary.y, vMcBary.z ) ), 0.0, 1.0 );
    float mcLod = clamp( vMcLod - mcOwn * ( vMcLogSpacing.y - vMcLogSpacing.x ), 0.0, mcTop );
    int mcL0 = int( floor( mcLod ) );
    float mcF = mcLod - floor( mcLod );
    vec4 mcColor = mcBilinear( mcL0 );
    if ( mcF > 0.0 ) mcColor = mix( mcColor, mcBilinear( min( mcL0 + 1, int( mcTop ) ) ), mcF );
    diffuseColor *= mcColor;
  }`);
    };
    material.needsUpdate = true;
  }
}
