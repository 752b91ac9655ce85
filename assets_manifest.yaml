# SynthHands toolkit asset manifest: every asset with id, kind, source, sha256, licence and attribution.
# Built into the cache by `synthhands assets build`, re-hashed by `synthhands assets verify`.
# Procedural entries are deterministic: regenerate their pins with `synthhands assets build --update-hashes`.
# Documentation: docs/assets.md
version: 1
assets:
- id: hand/webxr-generic-left
  kind: hand
  source:
    type: npm
    package: '@webxr-input-profiles/assets'
    version: 1.0.20
    tarball_sha256: 30df2a2268220fc0d0e034bed1550aabdd7a2500573c5216f64fc70d59c3d91e
    path: package/dist/profiles/generic-hand/left.glb
  licence: MIT
  attribution: WebXR Input Profiles generic hand (immersive-web/webxr-input-profiles), Copyright (c) 2019 Amazon
  sha256: bc67783144944ea1cda54d9247885825ea5fb9d4651469fe7d00be517a5c2b87
- id: hand/webxr-generic-right
  kind: hand
  source:
    type: npm
    package: '@webxr-input-profiles/assets'
    version: 1.0.20
    tarball_sha256: 30df2a2268220fc0d0e034bed1550aabdd7a2500573c5216f64fc70d59c3d91e
    path: package/dist/profiles/generic-hand/right.glb
  licence: MIT
  attribution: WebXR Input Profiles generic hand (immersive-web/webxr-input-profiles), Copyright (c) 2019 Amazon
  sha256: 291790c14f7f88a7f9bd35330c47392ed8e8d395ae6728f4bb7089f1bc1f2b96
- id: motion/iwer-relaxed
  kind: motion
  source:
    type: npm
    package: iwer
    version: 2.5.0
    tarball_sha256: e7eb4efa736c0b52c6917a6ed093f3a287fd7eb59a6d371f6ce857d602f59263
    path: package/lib/device/configs/hand/relaxed.js
  licence: MIT
  attribution: IWER (Immersive Web Emulation Runtime) hand poses, (c) Meta Platforms, Inc. and affiliates
  sha256: a31cdce348285f686a7dfd7acbeef4db313877a207ebaa36e004aa67eedb511e
- id: motion/iwer-pinch
  kind: motion
  source:
    type: npm
    package: iwer
    version: 2.5.0
    tarball_sha256: e7eb4efa736c0b52c6917a6ed093f3a287fd7eb59a6d371f6ce857d602f59263
    path: package/lib/device/configs/hand/pinch.js
  licence: MIT
  attribution: IWER (Immersive Web Emulation Runtime) hand poses, (c) Meta Platforms, Inc. and affiliates
  sha256: 352fe5a6f886dba296eb686ecc023ed9428c5b4f00d4f2bf21ffb75bf83db48b
- id: motion/iwer-point
  kind: motion
  source:
    type: npm
    package: iwer
    version: 2.5.0
    tarball_sha256: e7eb4efa736c0b52c6917a6ed093f3a287fd7eb59a6d371f6ce857d602f59263
    path: package/lib/device/configs/hand/point.js
  licence: MIT
  attribution: IWER (Immersive Web Emulation Runtime) hand poses, (c) Meta Platforms, Inc. and affiliates
  sha256: 28e259e125e379d3ba544d88c1069639b00811d0dac6a9c399b781be9eb97d6f
- id: hdri/city
  kind: hdri
  source:
    type: bpy
    path: studiolights/world/city.exr
  licence: CC0-1.0
  attribution: Greg Zaal, Poly Haven (https://polyhaven.com), as shipped in Blender's datafiles/studiolights/world
  sha256: 9e42abcd2fa3231e5c2485ca6dd64800534d157b7194ab7fe9cc3bf5a56d0256
- id: hdri/courtyard
  kind: hdri
  source:
    type: bpy
    path: studiolights/world/courtyard.exr
  licence: CC0-1.0
  attribution: Greg Zaal, Poly Haven (https://polyhaven.com), as shipped in Blender's datafiles/studiolights/world
  sha256: 6690b47725965531559380121e6878373eb599655e35fefd109a4bd0911366f3
- id: hdri/forest
  kind: hdri
  source:
    type: bpy
    path: studiolights/world/forest.exr
  licence: CC0-1.0
  attribution: Greg Zaal, Poly Haven (https://polyhaven.com), as shipped in Blender's datafiles/studiolights/world
  sha256: bdf2298244affa0f85509380fd130ac6d4dfaa3c856df065998f7f4c1a93dc0d
- id: hdri/interior
  kind: hdri
  source:
    type: bpy
    path: studiolights/world/interior.exr
  licence: CC0-1.0
  attribution: Greg Zaal, Poly Haven (https://polyhaven.com), as shipped in Blender's datafiles/studiolights/world
  sha256: e945ff5c1ddd7a3aaf05e9fb5c3bc9cb93c5518414febd44ed2c394e013f0cbd
- id: hdri/night
  kind: hdri
  source:
    type: bpy
    path: studiolights/world/night.exr
  licence: CC0-1.0
  attribution: Greg Zaal, Poly Haven (https://polyhaven.com), as shipped in Blender's datafiles/studiolights/world
  sha256: 17480af5547465d160f7307c92585cf30820ca563f87f066395decbad8ac32a4
- id: hdri/studio
  kind: hdri
  source:
    type: bpy
    path: studiolights/world/studio.exr
  licence: CC0-1.0
  attribution: Greg Zaal, Poly Haven (https://polyhaven.com), as shipped in Blender's datafiles/studiolights/world
  sha256: c36c7fd390b2cdf8693360cf3662cb1d710c95fa799d9f822f42997167839b56
- id: hdri/sunrise
  kind: hdri
  source:
    type: bpy
    path: studiolights/world/sunrise.exr
  licence: CC0-1.0
  attribution: Greg Zaal, Poly Haven (https://polyhaven.com), as shipped in Blender's datafiles/studiolights/world
  sha256: 6a1180126e4db7d01f134c5430ea43c1b263ab1a12faf58a444d9ce9c03f3a84
- id: hdri/sunset
  kind: hdri
  source:
    type: bpy
    path: studiolights/world/sunset.exr
  licence: CC0-1.0
  attribution: Greg Zaal, Poly Haven (https://polyhaven.com), as shipped in Blender's datafiles/studiolights/world
  sha256: 3bcafdda4f2d7b9759cc1d73004d34d721a274c29b1a0947be88a602dbac426b
- id: skin/female-0
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: female
      tone: 0
    seed: 1000
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 02194a97434517515bab917467a5616f98f1f54435cc5014630dc34e4efe97fb
- id: skin/female-1
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: female
      tone: 1
    seed: 1010
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 1549306cda6a114a58b977d534e9825b87c68261efa28d3a421526021b4bdf21
- id: skin/female-2
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: female
      tone: 2
    seed: 1020
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 5e738f530a8a3d0b2e00e800c2bbe1d6e761da02b1a6e0c28dc507d6795dc3e1
- id: skin/female-3
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: female
      tone: 3
    seed: 1030
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 24908f7c1859aa0e62043d8896dd01b53f1b436767e5687078a089c949ccb5b4
- id: skin/female-4
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: female
      tone: 4
    seed: 1040
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 20dfd67d484c799564941f64018edb7936e7a3acdea7127a6db9bacdab79c8b7
- id: skin/female-5
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: female
      tone: 5
    seed: 1050
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 2697aa85141dc8d23620fd199d5b0b38d38b870d7c0575734723cdd1c7abe18d
- id: skin/male-0
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: male
      tone: 0
    seed: 1001
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 7dd54ea2a653336b17e0899c7ad02b1a438cd7e96d3bc7ddb04f2dbecb85aba0
- id: skin/male-1
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: male
      tone: 1
    seed: 1011
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 9f332c92d59fdb3d5a6efaffc9c9358f2a8c9f7edbf3df0c9b75b87672b230f6
- id: skin/male-2
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: male
      tone: 2
    seed: 1021
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: dce95b8e64e67bacf174d29cddfee469cf9365b576e2bff384a0cdc32f449d80
- id: skin/male-3
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: male
      tone: 3
    seed: 1031
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 703f522154bb20990f35aa3d094030c13cd5281b048c39379386a71469dd0695
- id: skin/male-4
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: male
      tone: 4
    seed: 1041
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: fd95e40652455b1ce257db4b62951e4a0bd3cc355db89093b323a78e96815b5a
- id: skin/male-5
  kind: skin
  source:
    type: procedural
    generator: skin
    params:
      sex: male
      tone: 5
    seed: 1051
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c96c1cd6071be95ccf146d9b4e4e1abace052e55fb61e8efa1f24a5cc0a80f94
- id: object/bottle
  kind: object
  source:
    type: procedural
    generator: object
    params:
      family: bottle
    seed: 0
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: ac80c2e6975aaf841b8036fb31eb63db81f9e2664c4d75feb100d708de1ddf59
- id: object/mug
  kind: object
  source:
    type: procedural
    generator: object
    params:
      family: mug
    seed: 1
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 846d837f83396f0d5c0e682880b87486793e61b30ce5a8271d79c7aa62e81496
- id: object/ball
  kind: object
  source:
    type: procedural
    generator: object
    params:
      family: ball
    seed: 2
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 87e16be2411e0c61583c9e705475737c3c61c0c944a3972da927f04412fc27af
- id: object/box
  kind: object
  source:
    type: procedural
    generator: object
    params:
      family: box
    seed: 3
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 87557c758ae1bf1137b4937416bb07795da27aa215b0b5e7a43c9ac8819f470e
- id: object/knife
  kind: object
  source:
    type: procedural
    generator: object
    params:
      family: knife
    seed: 4
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: f2084597bcec975e25ad36cfac48f48354cd31cb24715e62008e583f63dd21a7
- id: object/sponge
  kind: object
  source:
    type: procedural
    generator: object
    params:
      family: sponge
    seed: 5
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 4029b82a6c88dafa765b42ab5c14d4eb7af44071e84b74b091d0243f33ba9979
- id: object/can
  kind: object
  source:
    type: procedural
    generator: object
    params:
      family: can
    seed: 6
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 89cc021e8e1e2f3634e2f42f4c1887126fd6bd00b8b7e090055ec546b0480bae
- id: texture/noise-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2000
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 32c817a1bd080daa59fb8b5471933df6045b9a480985eea4dfec4bc03ee3af9d
- id: texture/stripes-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2001
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 31cf30a5a00b0c90bd10db434288a66861e1b7232a12ffe4fead80f7c9a3a44c
- id: texture/checker-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2002
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 6410f82e383d77826ca972ce432078f4fd8b0f50ca5e17fbb5ed13426bcfb348
- id: texture/plaid-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2003
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c01bf46d2c58a11dea38ca7beeb42efd8a014a1b135e06e6a2e1c1e904c3712e
- id: texture/voronoi-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2004
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 16f48c10633e9a4476611b2c660fbd968ba7973c57cc27757600601eedf67b68
- id: texture/wood-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2005
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 1d0d97f921cdd52a19e9a567b518b84b5eb5dd456326ef7e0da67f63812d35d6
- id: texture/marble-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2006
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 64cd8f1075cdb7865f4a00595d92ed599f1cce8d3c975e2df2980d916f855f96
- id: texture/weave-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2007
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 7b5e0154b79a47f0647f16476cc6ad21c395a044730240bbc8e4a05275770bfb
- id: texture/dots-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2008
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: ecf3a925db468029808d0fd465156629074986df2884fe371e8a3e02106ad47b
- id: texture/camo-000
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2009
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c0d0ae7bce7bf3d5777af8dbce307acecd6c2189047fd20b733fcf33b065b40e
- id: texture/noise-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2010
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 61fab4aeddafeab7623f1a9873cbea5cb2eeab433068ac169297e7f5844fae5e
- id: texture/stripes-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2011
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 0165385fbaf45a09a58f608e3b65c1b27abe0de19e38a3f526445cdc27c963aa
- id: texture/checker-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2012
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: faf96d928b47406aa28fa6821e0a7b343de5470a67ad76b705e1cb7a59dcc3d6
- id: texture/plaid-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2013
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 0945fad36310e815e57334b0056eee803d253e51d2ba3e96cd840d42512b4ba7
- id: texture/voronoi-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2014
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 2e70a17c836a848409275cb758bf36ba2eb49b1731237226220c620c05ddbda3
- id: texture/wood-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2015
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 00052f6dc23a0fbe8b9483eba25ce00a9f40c38a01a7d87978568380f31589c6
- id: texture/marble-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2016
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 7991483d1b62dac6e88e572a6001e9b5fd90d936a5f2e6ffb890e71db767b35f
- id: texture/weave-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2017
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: d7b02f6c68aad99e193809e8db0f7937d09be5acff84634cdad0085dac3a9f3d
- id: texture/dots-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2018
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 89872dcf20fcf95ffe4eaee84efdec6a9a4091d465650fac258ba00a1b58afc5
- id: texture/camo-001
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2019
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 2a6615ed35333c9f6967dbf0f7021ce7a1e607bde2ae56059fa306b9b86266b8
- id: texture/noise-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2020
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 3e550214836692d56ebe529bbf9a944418aa8f3b3bf859ff1cba42f67fd229c4
- id: texture/stripes-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2021
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 9cf9148033f336fe2f6aeb0717731ab59501bc34a01618b81ed4a7f25874751d
- id: texture/checker-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2022
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 049e6fa6b3766dacab3fc9643f1f7dd0f2a21d906a8cf83f13d390b197810053
- id: texture/plaid-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2023
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 02f9cd19e5519d6b0e8deb169136a69fae4bf7e310045bca539e43cfd2e138a7
- id: texture/voronoi-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2024
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 0a1dea66593292806fbfb4fb5d7ae14dcd02448c90a80f69983722fe7552af3e
- id: texture/wood-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2025
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 5091556befe308cd83f58208cb35dfb6eb268ae2a22de0c824e592bff4c6f04b
- id: texture/marble-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2026
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 61e6691ce5038b7cb252bacf277f45ac90ea745177e8e164731b0d1a3c288273
- id: texture/weave-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2027
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 4dfe0a06b6c8cff1dbd7804b8588ebd271e7fe1bb6e15b2211fdd766863814e4
- id: texture/dots-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2028
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: fc0b2b621b29e5e19e93829f25dc885f79d31927cdecf4ae43a19f342164c5da
- id: texture/camo-002
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2029
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 6e7308685fba8b2dc38423047fb15a13548ecd73063f7881fca84f9dc3f57a49
- id: texture/noise-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2030
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 7b9e0fcc66e7639b0a674bc070ecdd74d44c7ae7f6bd22a8d82cde7f48c102dc
- id: texture/stripes-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2031
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: b4e45babc33e952211b1bcbdb329900b07d626ffa11f0660e8a0e2a5320291ad
- id: texture/checker-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2032
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 8ae75fef7062495072894231da26a781ef5b0c2ecbfa6118240139dacf852881
- id: texture/plaid-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2033
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 54406b30f141d78adf7756006ba699b69365e5a3321dee0cf5736160c05cb898
- id: texture/voronoi-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2034
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: d467a5aea0ee6dc4709d050518ab28ec84a8fb0a55c15003f83206ea25d17c3f
- id: texture/wood-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2035
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 2c8995e527f20f161ec2c85b7edc201a8edd1f71269b0335366000d6520ae65d
- id: texture/marble-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2036
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 3c37594b8c2ab06adfda1327e8d471e95abd872bd1e4b9de6f0afacfd372c573
- id: texture/weave-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2037
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: b4b5d43eb685ddad38d38f6a51561ba7851a001c20500ba19b99bf1760e2047b
- id: texture/dots-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2038
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 667d5500deb99b994c842118ee3dffc25681354c141191f734202728499b16f1
- id: texture/camo-003
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2039
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: a51cd839f8a6cb6e63c9df3534208e7da629f9e463be641c0ab48f436a235a94
- id: texture/noise-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2040
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c5e7d3487636e09c380bc385a34b9aa757e029159b4e150005214746db34a3e1
- id: texture/stripes-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2041
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 30c2524fd5aea53e7b421a61cbc8ceaa91f49bb2a9efd927f47d4b2a38df4dd1
- id: texture/checker-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2042
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 6fe221426260b7eba733db9b15f6fe95c355e0bccedcf7eaa6f4b29f8fc426f2
- id: texture/plaid-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2043
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c290b5739bf70b1b5ce3930568c33fa945279e42a881424eeb7964777b4c47f8
- id: texture/voronoi-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2044
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 5bf81232393806d7e4f22cf0320b20254cb4e7d09efdd0b8e1629dcc30cf5c53
- id: texture/wood-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2045
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: b8bfb762b719d85780412b37f60c860799977c45da9f4ff3cbbbee987bac704f
- id: texture/marble-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2046
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: f5d496b1810a40c90c7c293e491c53e49d3396bd652f09afa3b642fdbd43e1da
- id: texture/weave-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2047
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 3f71c758f5aad6d16178a70c86f10c4980da4bd6f5e4166b8c2d198c1a32d3e4
- id: texture/dots-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2048
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 517b999520852e60bc017128158e4d3837c6e1c32361349b781f89922dd1d4ae
- id: texture/camo-004
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2049
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 7bf0be727fa791fb3f3038205c624eb0763e497efb6108cad50a3b057653489f
- id: texture/noise-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2050
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: eb6f641ad1b9b1322b4191d9b553c102849275fcbbdf1fa519d4a8c993fd5bbc
- id: texture/stripes-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2051
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c78b8495e9fa7d21078f802964b05d27efee2a50b61f74ea5d41c3e183f68753
- id: texture/checker-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2052
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c7cfd066f076a3fd4ab93a30e14d9bb306cc19e38bdb1e256b88223da9978e6f
- id: texture/plaid-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2053
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 78bff2966072df41681dbaef7b47b1c7f14cb6ee42615c645f3956fc2c3be7a0
- id: texture/voronoi-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2054
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: e0317230386704b104bd7db2751dd001b19859473081093dbdf70b89a6c26a93
- id: texture/wood-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2055
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 5a28971a97d02d9a32eafb8fb67a70dedf0af985fab4aca08612461b35d422b5
- id: texture/marble-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2056
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 6b747ac4e638ddcf7cb45eeea9bb302204a326666c653ebfef74ceff5ce5aa78
- id: texture/weave-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2057
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: d243e5e49b0374a1aa085aea2a7cac4968aaac2ebc210c271acb2cda74a99036
- id: texture/dots-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2058
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 600d20d097dc0073b9b6ee2f044750d9ae60b60a38b448b3a0e6d28874ae25b4
- id: texture/camo-005
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2059
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: fe145a2582dbf68d0cad17a4c0ada7b435b4c76fa3d9813003f46e39365d8f45
- id: texture/noise-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2060
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 3bca3252dcebefc00cc9badb328380accb506679e63b797175b67ebf9b0dfd95
- id: texture/stripes-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2061
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 6e051b599461023e5a4020152665663ec1c15b0519cdbaab66a1b7cc4582ab7e
- id: texture/checker-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2062
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 666eb700b3a70785ef156564db22c6339893bf73d66ed3dca393dbdc1b366e0a
- id: texture/plaid-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2063
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 3d4ac5cdadacd5d5274fe0bd9d9c496aea343c41fe936365282d3af03ef27407
- id: texture/voronoi-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2064
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 4a15ec5f3b108772e79f4be7a68ea9b2ccdeaf9c8b41fc558338d2bd72862c54
- id: texture/wood-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2065
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c730c6dfa9957697838b23a60c46f260c29e4794999bc830c30d188ff41b156d
- id: texture/marble-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2066
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: be9974eefb8846a88455918583468d92c0e8b948ffde97dde246cc280c58a2b6
- id: texture/weave-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2067
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 85b8a9e9c05f4929de0565804333b9577caeade3b925f10979ab827701cbcdfc
- id: texture/dots-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2068
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 20d90caf3406a832d01ca702b9597da31edbd58fb15c895751430cca51bcbce5
- id: texture/camo-006
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2069
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 5520e5fe56578c74f0412d6826fe5c2890c9640c848d1efc880f5eb7242b700f
- id: texture/noise-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2070
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: f3d70b72bd139be4fb81ab849b983ce602da27617afeea110a09e8755c6b80b1
- id: texture/stripes-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2071
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 4184dff9ccbfefdcda3587d1b90cf4a798edfc2b89075f0aadadd3d4ad56459e
- id: texture/checker-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2072
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 353e465c17dff71139e12d25b7846fc0908b6314cc963ad94442f3f1af4552e1
- id: texture/plaid-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2073
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: d6016f6a6ca1931f0aaa8f2a87c9b1560e8f695d222f0c2fd182da30b981ca7f
- id: texture/voronoi-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2074
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: f75778259dd7393ec35320a26c026a8d71aacc67d71889c09be07b0ef45fefa5
- id: texture/wood-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2075
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 875c88b4cbe8d541c00177d329cc3129831cd5d74b43b3485bf276c58f8573f0
- id: texture/marble-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2076
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 2215289c1852bf03259872e5a5a437f7433faf6d1810ddd6589f26d66c32321d
- id: texture/weave-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2077
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: e4d3e7cf1c08ae6581d6a94a1e7de93e4d66f6bc6625ceaccd743dec750e9b32
- id: texture/dots-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2078
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 90edd36baa8cea1d7451f4c4e1062f68f9c97f67298a04acdc67174f6e6c96d8
- id: texture/camo-007
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2079
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 557b5a4d46e72a46751bb210be8a7b8c882af2929771d41ec3d6cc2939716223
- id: texture/noise-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2080
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 9ebcb840f3de1cece7d371d6760d27c95b924a86c43f29de310b8971d1c8987f
- id: texture/stripes-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2081
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 695da4c957252d1e781d4d3510fcb9899e07bfa0b96d3a7e66012f8c6d749adb
- id: texture/checker-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2082
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 7e7b77e6ef7d4cf51b7158f1dfc864d1af17b227374d6e6f4b91239393afcc5e
- id: texture/plaid-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2083
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 782d44cb5404b2639d06adbdd58f6cc51fa75856ea47bf40154cd73086b28c13
- id: texture/voronoi-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2084
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 4ad554486834b2b123f854dd394a49997c9bf30f97900b0412fd247c9105a54b
- id: texture/wood-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2085
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: d38a3947a07c5c2b81baa478aa5ee8535d9413770bc9178f450efa11a4b69757
- id: texture/marble-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2086
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 4ceeec6d195926937d19e0144a8a0bfe4f730c3166dcce5660f6328b7f078760
- id: texture/weave-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2087
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: bfb1b31209db7a872ed754e4feb05d20834443853f55dc70b21c1692eb4b93f4
- id: texture/dots-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2088
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: a73368385fc621c8a245aa47f5c448591007921d0348947f190bf679514f3304
- id: texture/camo-008
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2089
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: f1886c8d40f3628ef03660af84e7ba831191073335c04d3a1e7efdacd322d3b9
- id: texture/noise-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2090
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: b30583b99855c590320243f1e5a5f51408d84887643144154a7e224b8a96a172
- id: texture/stripes-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2091
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 0f1d8a699ded0187d4cec27187cff6078e93d7bd47ef91b5cf5999783cca1a5c
- id: texture/checker-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2092
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 5c6b8d7e5fcb85e467fafad87c1384e8d56d3b0429aa8a966041f0c2b507369d
- id: texture/plaid-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2093
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 2fd8a9ec8173d6c026b8b687c1f6e91e9c5bf2d424f7b4cff9541d08124d182b
- id: texture/voronoi-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2094
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 621ba5330dffdd9bc7a45915f2be7aca14ec8b6673839718f7d472dcc0c40662
- id: texture/wood-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2095
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: bfb14b5e4f8f51c308e695ecf8ec13e1c8a505b60cbf3f6fcb2c33daaf407eba
- id: texture/marble-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2096
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: feca9e1eb085da6b313041783a175e782171098524245b2ec702fc7050884380
- id: texture/weave-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2097
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 233cc654830f2250a385eb2716300abb3fbbee3590360d87ddbc6f6a1885e0c8
- id: texture/dots-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2098
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 563813963e17813f9567dd913837f4b366d455f1e7c85291966fcac0163bd9ec
- id: texture/camo-009
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2099
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 9c15d24a9d05c638b4cd286f619a90aeb4433f0ee01b712d35b56463f6380b7b
- id: texture/noise-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2100
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 926abe84cc300fc38c8816cf2234d8af48c812458f45872ba72cc56f8d963ed4
- id: texture/stripes-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2101
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: cfa95d44ded99a3abf38cb5a7cf5159fced3980df6a44f90a10af84063db0812
- id: texture/checker-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2102
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 8023e8f87e9eab36b5c41a73e0dcdc1e7064df98a1bcf30628e9cc4b197a4aeb
- id: texture/plaid-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2103
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 5f2215afd6cf84d0f78a79331501743a183f7080b5c5315fa667d0e59dee4bb3
- id: texture/voronoi-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2104
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: d935fdc62c881b1227b402a2eb93024b49bb2b2b61732b2e6de1c5b5b70bcfc4
- id: texture/wood-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2105
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: ce54ca927820e5b1b146ec248b7538f30d5bed86e9e453f2ef1919ef54bb3ae4
- id: texture/marble-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2106
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 6e9ac1db9b194f13fbe187e3f8a591ebb77e11fc34e8e3062f212819f1796cb1
- id: texture/weave-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2107
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: d9c31ec2a0b771da6a62994362ce3e668868abe44975fa2752f51ca49601e7ff
- id: texture/dots-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2108
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c86bfdd12367470136030a3b8c206ee04c89b7f4dea334326c22c281d2b3d86c
- id: texture/camo-010
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2109
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: ec124fea47f7a43dea6c028aaad8328de1bebf6cb82b1c1a13cd27a220016af9
- id: texture/noise-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2110
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 8790f07c38ade3faeb9459e3d3cf5aadf6107d080ccc58fccece7589654ded31
- id: texture/stripes-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2111
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 306f8b6a70c468960761da7dc860872ab0c9280ff0c343a816c083af9d88bde2
- id: texture/checker-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2112
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c62820e561f6a0593a08a2c6c71ea42e51c4d174f61caa10eb0d0b20800c3d4d
- id: texture/plaid-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2113
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 4a47bae2dd9817d26bfdcdc1bd1ce11a6d2877855f95e5ae0f70eca09574be8d
- id: texture/voronoi-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2114
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: c44e26c1a1698f2f6158cffd07ec3910b14df0733fef3a981cfa02313d55f07d
- id: texture/wood-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2115
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 8a8478f3162851dac277a093ab75310d1128ac90b6daccbb1c49637aea9d41a9
- id: texture/marble-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2116
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 1523aa28aa3c1c5b9730bd789c10a1bc33dea1e803c2286854060cce5c9713a8
- id: texture/weave-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2117
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: bf7cbe96903071ab4bfcbc5e141761e847a8bb38446c25e247a207c1b7e88d42
- id: texture/dots-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2118
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 0b2dda7580eefb9dcfa5cd7febc31d62cd2a6ec88c4ff7b2c0d54888c106336c
- id: texture/camo-011
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2119
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: a7b35f02f680ffc66c89e95c36bd9dee110081535358dec924bc3f4e3dff3ec5
- id: texture/noise-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2120
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: e04817bb33eb6376f52c359d57e296366d817ea872d6d0179d0bcedf4417655e
- id: texture/stripes-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2121
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: e01e391f3b905060e89f9d67dea2bea80ad62b1ce5c3b1e02c6d4fa872e52024
- id: texture/checker-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2122
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 788ad8be556ca3e3ba41c4187e8ff2e879b96e1597cd7b00bae7b7e291b24bcf
- id: texture/plaid-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2123
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 9f44460936a97cd3f262dfcb200fe19e227f8fff35dceaa4ee0ee42404c380c3
- id: texture/voronoi-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2124
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 3ddcf286f7c84968d593a0d84da3ef9574b19c06971697c9c8a3f00c6499670f
- id: texture/wood-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2125
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 85cc04c2c1d525bb34783917aba493aa3e030a1aa7ee20c65a426ffe46ea50d4
- id: texture/marble-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2126
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 74c8e6b95ea515eddba4c38d474ce45c6f099b6705365d7d51ea93a64705432c
- id: texture/weave-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2127
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: b0b856e58cebbc73bc3bc227f9ade97fe48a45ff05a912fbc942028af82d945b
- id: texture/dots-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2128
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 30b6c7d76fe4e84b6c59d2bed7b979e71a2f8517e0d6e7a6d6f7d0e6bef84ddd
- id: texture/camo-012
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2129
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: cac88edad053585dc8845f71c05a762787d6a38c8ca5d0c8f7d246e538faff89
- id: texture/noise-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2130
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 2493d22dc139d5c3fc3ec163f22d9b536d34b17681f3f06e19e007906a28fe77
- id: texture/stripes-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2131
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 79142130636e1816851683abb89a6a51592ece3358c3867a6ac04d440689e7fa
- id: texture/checker-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2132
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 201c79295fe302b7db619d524444c9a280735e80c42233e398f38ac336d7f214
- id: texture/plaid-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2133
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: afce1fdf917418791b4599ba8fcb1ae45f6d510381478e5d716409839d6f889c
- id: texture/voronoi-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2134
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 36d70df0360b447d2ed05edcd82af60a3fe9cdca768112b2095edce164996723
- id: texture/wood-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: wood
      size: 256
    seed: 2135
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 3f85d201334c39d35f0df974e91b527820c4e1cac1716263443945539fdc810c
- id: texture/marble-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: marble
      size: 256
    seed: 2136
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 17e4ac6867754242d276a234f63d94f47af7f22aec4f0ec4c86cc15e8991043f
- id: texture/weave-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: weave
      size: 256
    seed: 2137
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 1788fa2a4037fc68d19618722a1be065a129ed9c25ee016800399e2ff146aa81
- id: texture/dots-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: dots
      size: 256
    seed: 2138
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 8be87b9f5f35193eeaeebc9d2735dd09a6428790803fee3bc4dd393ef039b3eb
- id: texture/camo-013
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: camo
      size: 256
    seed: 2139
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 7e4249a1ed30f35146d907032107e3b902bc8874c9b7239940221b611d9fc8b5
- id: texture/noise-014
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: noise
      size: 256
    seed: 2140
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 7a5df41c8cf8e0740d91716dc4078790166a5adf510cd09631398825039d5055
- id: texture/stripes-014
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: stripes
      size: 256
    seed: 2141
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 42fe6bbfb365c6c68269004ef934679dcff7c0801f4d61b0c725de1ce6ef4a3f
- id: texture/checker-014
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: checker
      size: 256
    seed: 2142
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 9687eb121e0c98afa3d33d82c11c166ee0b45c4cc06da969bbe76daaaae57df7
- id: texture/plaid-014
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: plaid
      size: 256
    seed: 2143
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 9fc79b398626a5d8a7b388dac925901870587c2365db5dd5cfea00485890425b
- id: texture/voronoi-014
  kind: texture
  source:
    type: procedural
    generator: texture
    params:
      family: voronoi
      size: 256
    seed: 2144
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine)
  sha256: 84fb2298cc0fecbd077f29f1b0277a82657f5ce0d46f080456c404a1190ad3b0
- id: texture/skimage-astronaut
  kind: texture
  source:
    type: skimage
    path: astronaut.png
    params:
      size: 256
  licence: Public-Domain
  attribution: NASA (Eileen Collins), via scikit-image
  sha256: c42796be06a22bda8b848bc3070370a0b9b1b5e36da0e63a60de9f458ffe11e6
- id: texture/skimage-brick
  kind: texture
  source:
    type: skimage
    path: brick.png
    params:
      size: 256
  licence: CC0-1.0
  attribution: CC0Textures Bricks25, via scikit-image
  sha256: 2fe426d2d53aed4f2e33a5ffa13dab8489ac5783c6a977364b528414fd6bdd41
- id: texture/skimage-camera
  kind: texture
  source:
    type: skimage
    path: camera.png
    params:
      size: 256
  licence: CC0-1.0
  attribution: Lav Varshney, via scikit-image
  sha256: 6f0560eec4bc9fd97c974e4284fb9f076f362367355354d35ed444e947b65d70
- id: texture/skimage-chelsea
  kind: texture
  source:
    type: skimage
    path: chelsea.png
    params:
      size: 256
  licence: CC0-1.0
  attribution: Stefan van der Walt, via scikit-image
  sha256: 811cca5f74d8b23ed155c06f22517c1d85d01e9349ce60c54f6cd0cee30dfa06
- id: texture/skimage-coffee
  kind: texture
  source:
    type: skimage
    path: coffee.png
    params:
      size: 256
  licence: CC0-1.0
  attribution: Rachel Michetti, via scikit-image
  sha256: 58e103a1266ba099e9c5ef75fe5df6c6f65d769d1e878ff8286623325e7910dd
- id: texture/skimage-grass
  kind: texture
  source:
    type: skimage
    path: grass.png
    params:
      size: 256
  licence: CC0-1.0
  attribution: linolafett (DeviantArt), via scikit-image
  sha256: daa24d67c2ec378203bac06851d4aa288d769150ee52c6d2102057e5a3a0cec0
- id: texture/skimage-gravel
  kind: texture
  source:
    type: skimage
    path: gravel.png
    params:
      size: 256
  licence: CC0-1.0
  attribution: CC0Textures Gravel04, via scikit-image
  sha256: 231ae42622a1d45a454f5b96c2b3af15f7e75a1a91292065cca247a3f209d805
- id: texture/skimage-hubble
  kind: texture
  source:
    type: skimage
    path: hubble_deep_field.jpg
    params:
      size: 256
  licence: Public-Domain
  attribution: NASA Hubble deep field, via scikit-image
  sha256: 0fc454262bbc94f15955e88cf368ab494b95cb5c1370cc930f185adaefa674ce
- id: texture/skimage-moon
  kind: texture
  source:
    type: skimage
    path: moon.png
    params:
      size: 256
  licence: Public-Domain
  attribution: Stefan van der Walt, via scikit-image
  sha256: f796b9ffa7b22960e10afe2bef3bcc5345c8edb24e5e9a85cd4a6def4e04427c
- id: texture/skimage-rocket
  kind: texture
  source:
    type: skimage
    path: rocket.jpg
    params:
      size: 256
  licence: Public-Domain
  attribution: SpaceX, via scikit-image
  sha256: fa0112b313c92a109d1e666c29484f7d5336c27e7b4aa41cd36239653fa3bcf0
background_bank:
  scenes:
  - desk
  - kitchen
  - shelf
  - office
  - corridor
  seed: 7
  default_count: 20
  full_count: 10000
  samples: 4
  licence: CC0-1.0
  attribution: SynthHands toolkit (procedural, generated on the user's machine); lit by the Poly Haven HDRIs in Blender's datafiles
