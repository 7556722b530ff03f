# The embedded default world: household-like objects, rendered procedurally (vision/datasets/synthetic.py).
#
# Each category (a Washington RGB-D category id) is a union of primitive parts standing on the
# turntable (y = 0, y up, metres). An instance draws a scale within `scale`, stretches each axis
# by up to +-`stretch`, and picks for every material one colour from `colours`, one pattern
# colour from `second` (default: any colour of the material, shifted in hue) and one texture;
# with chance `free` a material ignores its palette and textures (man-made things come in any
# colour), and the instance rests in one of its `poses` (whole-object turns, degrees).
#
# part:     shape (ellipsoid | cylinder | cone | box), size [x, y, z] (full extents), at [x, y, z]
#           (centre), tilt [x, y, z] degrees, taper (cone: top / bottom diameter), material
# material: colours, second, textures (plain blotch speckle stripes vstripes band checker grid dots
#           noise), shine (0 matte .. 1 glossy), hue (random hue jitter, fraction of the circle)
version: 1
instances: 6
categories:
  apple:
    parts:
      - {shape: ellipsoid, size: [0.080, 0.072, 0.080], at: [0, 0.036, 0], material: skin}
      - {shape: cylinder, size: [0.005, 0.018, 0.005], at: [0, 0.078, 0], tilt: [12, 0, 8], material: stem}
    materials:
      skin: {colours: ["#b8141c", "#d23a1e", "#8fbf3a", "#d9c23a", "#a52a4a"], second: ["#e8d040", "#6a0a10", "#c06020"], textures: [blotch, speckle, stripes], shine: 0.5}
      stem: {colours: ["#5a3a1a"], textures: [plain]}
  orange:
    parts:
      - {shape: ellipsoid, size: [0.078, 0.075, 0.078], at: [0, 0.0375, 0], material: peel}
    materials:
      peel: {colours: ["#f08a14", "#e87a0a", "#f5a020"], second: ["#c86a08", "#f7b84a"], textures: [speckle, noise], shine: 0.3, hue: 0.01}
  lime:
    parts:
      - {shape: ellipsoid, size: [0.055, 0.050, 0.062], at: [0, 0.025, 0], material: peel}
    materials:
      peel: {colours: ["#5aa02a", "#3f8a1e", "#7ab83a"], second: ["#a8d060", "#2a6010"], textures: [speckle, noise, blotch], shine: 0.4, hue: 0.02}
  lemon:
    parts:
      - {shape: ellipsoid, size: [0.060, 0.058, 0.085], at: [0, 0.029, 0], material: peel}
      - {shape: ellipsoid, size: [0.014, 0.014, 0.016], at: [0, 0.029, 0.042], material: peel}
      - {shape: ellipsoid, size: [0.012, 0.012, 0.014], at: [0, 0.029, -0.042], material: peel}
    materials:
      peel: {colours: ["#f2d624", "#e8c818", "#f5e050"], second: ["#c8b010", "#f8f0a0"], textures: [speckle, noise], shine: 0.4, hue: 0.015}
  peach:
    parts:
      - {shape: ellipsoid, size: [0.072, 0.068, 0.070], at: [0, 0.034, 0], material: skin}
    materials:
      skin: {colours: ["#f0a060", "#e89050", "#f4b878"], second: ["#d04030", "#c0503a", "#e86850"], textures: [blotch, noise], shine: 0.1}
  tomato:
    parts:
      - {shape: ellipsoid, size: [0.070, 0.052, 0.070], at: [0, 0.026, 0], material: skin}
      - {shape: cone, size: [0.018, 0.006, 0.018], at: [0, 0.053, 0], taper: 0.3, material: calyx}
    materials:
      skin: {colours: ["#d8201a", "#c01810", "#e8401c", "#e87a1a"], second: ["#f06030", "#a01008"], textures: [plain, blotch], shine: 0.7, hue: 0.01}
      calyx: {colours: ["#3a7a20"], textures: [plain]}
  potato:
    poses: [[0, 0, 0], [0, 0, 90]]
    parts:
      - {shape: ellipsoid, size: [0.065, 0.048, 0.095], at: [0, 0.024, 0], tilt: [0, 20, 6], material: skin}
      - {shape: ellipsoid, size: [0.050, 0.040, 0.060], at: [0.008, 0.022, 0.020], tilt: [0, -15, 0], material: skin}
    materials:
      skin: {colours: ["#b08a58", "#c09a62", "#9a7040", "#b0604a"], second: ["#6a4a28", "#d8b880"], textures: [speckle, noise, blotch], shine: 0.05, hue: 0.01}
  onion:
    parts:
      - {shape: ellipsoid, size: [0.078, 0.070, 0.078], at: [0, 0.035, 0], material: skin}
      - {shape: cone, size: [0.022, 0.022, 0.022], at: [0, 0.076, 0], taper: 0.25, material: skin}
    materials:
      skin: {colours: ["#c0803a", "#a8602a", "#e8dcc0", "#7a2a4a"], second: ["#8a5020", "#f0e8d8", "#50183a"], textures: [vstripes, noise], shine: 0.3}
  bell_pepper:
    parts:
      - {shape: ellipsoid, size: [0.050, 0.085, 0.050], at: [0.018, 0.0425, 0.010], material: skin}
      - {shape: ellipsoid, size: [0.050, 0.080, 0.050], at: [-0.018, 0.040, 0.010], material: skin}
      - {shape: ellipsoid, size: [0.050, 0.082, 0.050], at: [0, 0.041, -0.020], material: skin}
      - {shape: cylinder, size: [0.010, 0.025, 0.010], at: [0, 0.090, 0], material: stem}
    materials:
      skin: {colours: ["#d01810", "#2a8a20", "#f0c010", "#f07a10"], second: ["#600a08", "#104010"], textures: [plain, blotch], shine: 0.9, hue: 0.01}
      stem: {colours: ["#3a6a20"], textures: [plain]}
  banana:
    parts:
      - {shape: ellipsoid, size: [0.036, 0.034, 0.080], at: [0.018, 0.018, -0.060], tilt: [0, -30, 0], material: peel}
      - {shape: ellipsoid, size: [0.038, 0.036, 0.090], at: [0, 0.019, 0], material: peel}
      - {shape: ellipsoid, size: [0.036, 0.034, 0.080], at: [0.018, 0.018, 0.060], tilt: [0, 30, 0], material: peel}
      - {shape: cylinder, size: [0.010, 0.010, 0.030], at: [0.032, 0.018, 0.105], tilt: [90, 0, 0], material: tip}
    materials:
      peel: {colours: ["#f0d030", "#e8c020", "#c8c040", "#f0d860"], second: ["#5a3a10", "#8aa030"], textures: [plain, speckle, vstripes], shine: 0.3, hue: 0.01}
      tip: {colours: ["#4a3018"], textures: [plain]}
  mushroom:
    parts:
      - {shape: ellipsoid, size: [0.060, 0.032, 0.060], at: [0, 0.040, 0], material: cap}
      - {shape: cylinder, size: [0.020, 0.036, 0.020], at: [0, 0.018, 0], material: stalk}
    materials:
      cap: {colours: ["#f0e8dc", "#b89070", "#8a6040"], second: ["#d0c0a8", "#604020"], textures: [plain, noise, speckle], shine: 0.2}
      stalk: {colours: ["#f0ece0", "#d8ccb8"], textures: [plain]}
  garlic:
    parts:
      - {shape: ellipsoid, size: [0.055, 0.045, 0.055], at: [0, 0.0225, 0], material: skin}
      - {shape: cone, size: [0.018, 0.020, 0.018], at: [0, 0.052, 0], taper: 0.3, material: skin}
    materials:
      skin: {colours: ["#f2ede0", "#e8dcc8", "#ead8e0"], second: ["#c8a8b8", "#b0a080"], textures: [vstripes, noise], shine: 0.2, hue: 0.02}
  soda_can:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: cylinder, size: [0.066, 0.122, 0.066], at: [0, 0.061, 0], material: label}
      - {shape: cone, size: [0.066, 0.008, 0.066], at: [0, 0.126, 0], taper: 0.8, material: metal}
    materials:
      label: {colours: ["#c81020", "#1030a0", "#f0f0f0", "#20a040", "#f0c000", "#202020"], textures: [band, stripes, vstripes, checker], shine: 0.8, hue: 0.02}
      metal: {colours: ["#c0c0c8"], textures: [plain], shine: 0.9}
  food_can:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: cylinder, size: [0.075, 0.110, 0.075], at: [0, 0.055, 0], material: label}
      - {shape: cylinder, size: [0.076, 0.006, 0.076], at: [0, 0.113, 0], material: metal}
    materials:
      label: {colours: ["#e8e0c8", "#d02020", "#20804a", "#f0a020", "#2050a0"], textures: [band, dots, noise], shine: 0.4, hue: 0.03}
      metal: {colours: ["#b8b8b8"], textures: [stripes], shine: 0.9}
  water_bottle:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: cylinder, size: [0.066, 0.150, 0.066], at: [0, 0.075, 0], material: body}
      - {shape: cone, size: [0.066, 0.040, 0.066], at: [0, 0.170, 0], taper: 0.45, material: body}
      - {shape: cylinder, size: [0.032, 0.020, 0.032], at: [0, 0.200, 0], material: cap}
    materials:
      body: {colours: ["#c8dcec", "#a8c8e0", "#d8e8e8", "#88a8c8"], second: ["#2060c0", "#f0f0f0"], textures: [band, stripes, plain], shine: 0.9, hue: 0.02}
      cap: {colours: ["#1040a0", "#f0f0f0", "#20a050", "#d02020"], textures: [plain], shine: 0.5}
  shampoo:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: ellipsoid, size: [0.070, 0.160, 0.040], at: [0, 0.080, 0], material: body}
      - {shape: cylinder, size: [0.030, 0.030, 0.030], at: [0, 0.170, 0], material: cap}
    materials:
      body: {colours: ["#f0e8f0", "#2a70c0", "#e83070", "#f0c020", "#40b0a0", "#f0f0f0"], textures: [band, plain, vstripes], shine: 0.7, hue: 0.03}
      cap: {colours: ["#f0f0f0", "#202020", "#c0c0c0"], textures: [plain], shine: 0.6}
  coffee_mug:
    free: 0.5
    parts:
      - {shape: cylinder, size: [0.082, 0.095, 0.082], at: [0, 0.0475, 0], material: ceramic}
      - {shape: box, size: [0.014, 0.060, 0.012], at: [0.050, 0.050, 0], material: ceramic}
      - {shape: box, size: [0.014, 0.012, 0.012], at: [0.044, 0.076, 0], material: ceramic}
      - {shape: box, size: [0.014, 0.012, 0.012], at: [0.044, 0.024, 0], material: ceramic}
    materials:
      ceramic: {colours: ["#f4f4f0", "#202020", "#c02020", "#2050a0", "#f0c030", "#60a060"], textures: [plain, band, dots, stripes], shine: 0.8, hue: 0.03}
  bowl:
    free: 0.5
    parts:
      - {shape: cone, size: [0.080, 0.060, 0.080], at: [0, 0.030, 0], taper: 1.9, material: ceramic}
      - {shape: cylinder, size: [0.138, 0.002, 0.138], at: [0, 0.0605, 0], material: inside}
    materials:
      ceramic: {colours: ["#f4f4f0", "#3050a0", "#c04030", "#e0c080", "#80b0a0"], textures: [plain, stripes, dots], shine: 0.7, hue: 0.03}
      inside: {colours: ["#e8e8e0", "#d0d8e0", "#f0e0c8"], textures: [plain, noise], shine: 0.5}
  plate:
    free: 0.5
    parts:
      - {shape: cone, size: [0.160, 0.018, 0.160], at: [0, 0.009, 0], taper: 1.4, material: ceramic}
    materials:
      ceramic: {colours: ["#f4f4f0", "#e8e0d0", "#3060a0", "#c0d8c0"], second: ["#2040a0", "#c03020", "#d0a020"], textures: [plain, stripes, dots], shine: 0.8}
  pitcher:
    free: 0.5
    parts:
      - {shape: cone, size: [0.110, 0.180, 0.110], at: [0, 0.090, 0], taper: 0.75, material: body}
      - {shape: box, size: [0.016, 0.120, 0.014], at: [-0.068, 0.100, 0], material: body}
      - {shape: cone, size: [0.030, 0.030, 0.030], at: [0.045, 0.170, 0], tilt: [0, 0, -30], taper: 1.5, material: body}
    materials:
      body: {colours: ["#f0f0ec", "#c8e0f0", "#e0a040", "#80a0c0", "#d04040"], textures: [plain, band, vstripes], shine: 0.7, hue: 0.03}
  cereal_box:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0], [0, 0, 90]]
    parts:
      - {shape: box, size: [0.190, 0.280, 0.065], at: [0, 0.140, 0], material: cardboard}
    materials:
      cardboard: {colours: ["#f0c020", "#d02020", "#2060c0", "#f0f0f0", "#40a040", "#8a3ab0"], textures: [band, checker, noise, dots], shine: 0.2, hue: 0.03}
  food_box:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: box, size: [0.140, 0.100, 0.050], at: [0, 0.050, 0], material: cardboard}
    materials:
      cardboard: {colours: ["#f0f0f0", "#d04020", "#2050a0", "#f0b020", "#208060", "#603020"], textures: [band, stripes, noise], shine: 0.2, hue: 0.03}
  kleenex:
    free: 0.5
    poses: [[0, 0, 0], [0, 0, 90]]
    parts:
      - {shape: box, size: [0.120, 0.110, 0.120], at: [0, 0.055, 0], material: cardboard}
      - {shape: box, size: [0.060, 0.010, 0.030], at: [0, 0.112, 0], material: tissue}
    materials:
      cardboard: {colours: ["#a0c8e8", "#f0c0d0", "#c8e0a8", "#f0e0a0", "#e8e8f0"], textures: [dots, stripes, noise, checker], shine: 0.1, hue: 0.04}
      tissue: {colours: ["#fafafa"], textures: [plain], shine: 0.0}
  sponge:
    free: 0.5
    parts:
      - {shape: box, size: [0.090, 0.025, 0.060], at: [0, 0.0125, 0], material: foam}
      - {shape: box, size: [0.090, 0.010, 0.060], at: [0, 0.030, 0], material: scrub}
    materials:
      foam: {colours: ["#f0d830", "#f0a030", "#e8e070", "#60b0e0"], textures: [speckle, noise], shine: 0.0, hue: 0.02}
      scrub: {colours: ["#208040", "#1a5a30", "#3050a0"], textures: [noise, speckle], shine: 0.0}
  cell_phone:
    free: 0.5
    poses: [[0, 0, 0], [80, 0, 0]]
    parts:
      - {shape: box, size: [0.065, 0.012, 0.130], at: [0, 0.006, 0], material: shell}
      - {shape: box, size: [0.055, 0.002, 0.105], at: [0, 0.0125, 0], material: screen}
    materials:
      shell: {colours: ["#202020", "#c0c0c8", "#f0f0f0", "#c02030", "#2040a0"], textures: [plain], shine: 0.6, hue: 0.02}
      screen: {colours: ["#101418", "#182030"], second: ["#304060", "#506080"], textures: [plain, grid], shine: 1.0}
  calculator:
    free: 0.5
    poses: [[0, 0, 0], [80, 0, 0]]
    parts:
      - {shape: box, size: [0.080, 0.015, 0.140], at: [0, 0.0075, 0], material: keys}
      - {shape: box, size: [0.060, 0.003, 0.030], at: [0, 0.0165, -0.045], material: display}
    materials:
      keys: {colours: ["#303030", "#e8e8e0", "#404a60"], second: ["#a0a0a0", "#e04020", "#202020"], textures: [grid], shine: 0.3}
      display: {colours: ["#98a890", "#506050"], textures: [plain], shine: 0.8}
  keyboard:
    free: 0.5
    parts:
      - {shape: box, size: [0.440, 0.025, 0.140], at: [0, 0.0125, 0], material: keys}
    materials:
      keys: {colours: ["#202020", "#e8e8e8", "#c8c8d0"], second: ["#808080", "#404040", "#f8f8f8"], textures: [grid], shine: 0.3}
  flashlight:
    free: 0.5
    parts:
      - {shape: cylinder, size: [0.030, 0.140, 0.030], at: [0, 0.017, 0], tilt: [90, 0, 0], material: body}
      - {shape: cone, size: [0.030, 0.040, 0.030], at: [0, 0.020, 0.090], tilt: [90, 0, 0], taper: 1.5, material: head}
    materials:
      body: {colours: ["#202020", "#c02020", "#2050a0", "#f0c020", "#808080"], textures: [plain, stripes, checker], shine: 0.7, hue: 0.02}
      head: {colours: ["#c0c0c8", "#202020"], textures: [plain], shine: 0.9}
  dry_battery:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: cylinder, size: [0.014, 0.050, 0.014], at: [0, 0.025, 0], material: wrap}
      - {shape: cylinder, size: [0.005, 0.002, 0.005], at: [0, 0.051, 0], material: metal}
    materials:
      wrap: {colours: ["#202020", "#d06010", "#2050c0", "#c0a020", "#b0b0b0"], second: ["#e0a020", "#f0f0f0", "#c02020"], textures: [band, stripes], shine: 0.8}
      metal: {colours: ["#c8c8c8"], textures: [plain], shine: 1.0}
  marker:
    free: 0.5
    parts:
      - {shape: cylinder, size: [0.018, 0.100, 0.018], at: [0, 0.009, 0], tilt: [90, 0, 0], material: barrel}
      - {shape: cylinder, size: [0.020, 0.040, 0.020], at: [0, 0.010, 0.065], tilt: [90, 0, 0], material: cap}
    materials:
      barrel: {colours: ["#f0f0f0", "#202020", "#808080"], second: ["#202020", "#c02020"], textures: [plain, band], shine: 0.5}
      cap: {colours: ["#c02020", "#2040c0", "#20a040", "#202020", "#f0a000", "#8020a0"], textures: [plain], shine: 0.6, hue: 0.02}
  glue_stick:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: cylinder, size: [0.028, 0.080, 0.028], at: [0, 0.040, 0], material: tube}
      - {shape: cylinder, size: [0.030, 0.030, 0.030], at: [0, 0.095, 0], material: cap}
    materials:
      tube: {colours: ["#f0f0f0", "#f0d020", "#a0c8f0", "#f08020"], second: ["#c02020", "#2040a0"], textures: [band, plain], shine: 0.5}
      cap: {colours: ["#c02020", "#2040a0", "#f0f0f0", "#8020a0"], textures: [plain], shine: 0.6}
  lightbulb:
    free: 0.2
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: ellipsoid, size: [0.060, 0.065, 0.060], at: [0, 0.082, 0], material: glass}
      - {shape: cone, size: [0.030, 0.025, 0.030], at: [0, 0.045, 0], taper: 1.5, material: glass}
      - {shape: cylinder, size: [0.026, 0.030, 0.026], at: [0, 0.018, 0], material: base}
    materials:
      glass: {colours: ["#f8f8f0", "#f0ece0", "#e8f0f8"], textures: [plain], shine: 1.0, hue: 0.02}
      base: {colours: ["#b0a890", "#c0c0c0"], textures: [stripes], shine: 0.9}
  food_jar:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: cylinder, size: [0.075, 0.100, 0.075], at: [0, 0.050, 0], material: glass}
      - {shape: cylinder, size: [0.070, 0.018, 0.070], at: [0, 0.109, 0], material: lid}
    materials:
      glass: {colours: ["#c03018", "#e0b040", "#603010", "#d0d0a0", "#a02040"], textures: [band, noise, plain], shine: 0.9, hue: 0.02}
      lid: {colours: ["#d0b040", "#f0f0f0", "#c02020", "#20a040"], textures: [plain, stripes], shine: 0.8}
  instant_noodles:
    free: 0.5
    poses: [[0, 0, 0], [90, 0, 0]]
    parts:
      - {shape: cone, size: [0.080, 0.100, 0.080], at: [0, 0.050, 0], taper: 1.3, material: cup}
      - {shape: cylinder, size: [0.106, 0.003, 0.106], at: [0, 0.1015, 0], material: lid}
    materials:
      cup: {colours: ["#f0f0f0", "#d02020", "#f0c020", "#f07020"], second: ["#d02020", "#202020", "#f0c020"], textures: [band, stripes, dots], shine: 0.3, hue: 0.02}
      lid: {colours: ["#e0e0e0", "#c0a060", "#f0f0f0"], textures: [plain, noise], shine: 0.6}
  toothpaste:
    free: 0.5
    poses: [[0, 0, 0], [0, 0, 90]]
    parts:
      - {shape: box, size: [0.190, 0.040, 0.045], at: [0, 0.020, 0], material: carton}
    materials:
      carton: {colours: ["#f0f0f0", "#d02020", "#2050c0", "#20a0a0"], second: ["#d02020", "#2050c0", "#f0f0f0"], textures: [band, stripes, vstripes], shine: 0.3}
  binder:
    free: 0.5
    poses: [[0, 0, 0], [0, 0, 90]]
    parts:
      - {shape: box, size: [0.060, 0.300, 0.260], at: [0, 0.150, 0], material: cover}
    materials:
      cover: {colours: ["#2040a0", "#202020", "#c02020", "#20a040", "#f0f0f0", "#f0c020"], textures: [plain, band, noise], shine: 0.5, hue: 0.02}
  stapler:
    free: 0.5
    parts:
      - {shape: box, size: [0.040, 0.030, 0.150], at: [0, 0.015, 0], material: base}
      - {shape: box, size: [0.032, 0.022, 0.140], at: [0, 0.041, 0.004], tilt: [-4, 0, 0], material: top}
    materials:
      base: {colours: ["#202020", "#404040"], textures: [plain], shine: 0.5}
      top: {colours: ["#c02020", "#202020", "#2050a0", "#808088", "#f0f0f0"], textures: [plain], shine: 0.8, hue: 0.02}
  camera:
    free: 0.5
    poses: [[0, 0, 0], [0, 90, 0]]
    parts:
      - {shape: box, size: [0.110, 0.065, 0.040], at: [0, 0.0325, 0], material: body}
      - {shape: cylinder, size: [0.045, 0.035, 0.045], at: [0.015, 0.032, 0.035], tilt: [90, 0, 0], material: lens}
    materials:
      body: {colours: ["#202020", "#c0c0c8", "#303848", "#a02020"], textures: [plain, noise], shine: 0.6, hue: 0.02}
      lens: {colours: ["#101010", "#404040"], textures: [stripes, plain], shine: 1.0}
