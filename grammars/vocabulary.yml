# What the robot can name: the attributes (slot names) and, for each, its values and the
# words people use for them. Format: grammars/README.md.
#
# A value is either a list of forms (the first is how the robot says it) or a mapping
# {forms: [...], say: "..."} where `say` is the spoken phrase with its article when the
# plain "a/an + first form" rule is wrong ("a pair of scissors", "some greens").
# Forms are lower-case words; articles and possessives ("a", "my") are stripped before
# lookup, so write "mug", not "a mug". A form may belong to one value per attribute only.
version: 1
# The attribute a question is about when it names none ("what is this?" is ask()).
default_attribute: obj
attributes:
  obj:
    # Words for the attribute itself: "what is its name?", "what is this object?"
    names: [name, object, thing, category, item]
    # Values are nouns: "an orange" is the fruit, bare "orange" leans to the colour.
    noun: true
    # A label nobody listed is still a label: "this is a kettle" -> inform(obj=kettle).
    open: true
    values:
      apple: [apple, apples]
      ball: [ball, football, tennis ball, soccer ball, baseball, rubber ball]
      banana: [banana, bananas]
      bell_pepper: [bell pepper, pepper, capsicum, sweet pepper, paprika]
      binder: [binder, ring binder, folder, file folder]
      bowl: [bowl, soup bowl, cereal bowl]
      calculator: [calculator, pocket calculator]
      camera: [camera, digital camera, photo camera]
      cap: [cap, baseball cap, hat]
      cell_phone: [cell phone, mobile phone, phone, mobile, smartphone, cellphone, telephone]
      cereal_box: [cereal box, box of cereal, box of cereals, cereal, cereals, cornflakes box]
      coffee_mug: [coffee mug, mug, coffee cup, cup of coffee, tea mug, cup, teacup, tea cup, mug of coffee, mug of tea, cup of tea]
      comb: [comb, hair comb]
      dry_battery: [battery, dry battery, batteries]
      flashlight: [flashlight, torch, flash light]
      food_bag: [food bag, bag of chips, bag of crisps, snack bag, bag of food, chips bag, packet of crisps, packet of chips, crisps, chips, crisp packet, bag of snacks]
      food_box: [food box, box of food, snack box, box of crackers, cracker box]
      food_can: [food can, can of food, tin can, tin of food, can of beans, tin]
      food_cup: [food cup, cup of food, yogurt cup, yoghurt cup, pudding cup]
      food_jar: [food jar, jar of food, jar, jam jar, jar of jam]
      garlic: {forms: [garlic, garlic bulb, bulb of garlic, head of garlic], say: some garlic}
      glue_stick: [glue stick, glue, stick of glue, gluestick]
      greens: {forms: [greens, lettuce, salad, spinach, cabbage], say: some greens}
      hand_towel: [hand towel, towel, face towel, tea towel]
      instant_noodles: {forms: [instant noodles, noodles, pack of noodles, packet of noodles, packet of instant noodles, ramen, cup noodles, noodle soup, instant noodle, instant noodle cup, noodle cup, cup of noodles, noodle], say: some instant noodles}
      keyboard: [keyboard, computer keyboard]
      kleenex: {forms: [kleenex, tissues, tissue box, box of tissues, paper tissues, tissue], say: a box of kleenex}
      lemon: [lemon, lemons]
      lightbulb: [lightbulb, light bulb, bulb, lamp bulb]
      lime: [lime, limes]
      marker: [marker, marker pen, felt pen, felt tip pen, highlighter, sharpie]
      mushroom: [mushroom, mushrooms, champignon]
      notebook: [notebook, notepad, exercise book, jotter]
      onion: [onion, onions, red onion]
      orange: [orange, oranges, tangerine, mandarin]
      peach: [peach, peaches, nectarine]
      pear: [pear, pears]
      pitcher: [pitcher, jug, water jug, carafe]
      plate: [plate, dish, dinner plate]
      pliers: {forms: [pliers, pair of pliers, plier], say: a pair of pliers}
      potato: [potato, potatoes, spud]
      rubber_eraser: [rubber eraser, eraser, rubber]
      scissors: {forms: [scissors, pair of scissors, scissor], say: a pair of scissors}
      shampoo: [shampoo, shampoo bottle, bottle of shampoo, hair shampoo]
      soda_can: [soda can, can of soda, can of coke, coke can, soft drink can, drink can, soda, coke, can of pop]
      sponge: [sponge, kitchen sponge, dish sponge]
      stapler: [stapler, staple gun, stapling machine]
      tomato: [tomato, tomatoes, cherry tomato]
      toothbrush: [toothbrush, tooth brush]
      toothpaste: {forms: [toothpaste, tube of toothpaste, tooth paste, toothpaste tube], say: a tube of toothpaste}
      water_bottle: [water bottle, bottle of water, bottle, drinking bottle, plastic bottle]
  color:
    names: [colour, color, colours, colors]
    values:
      red: [red, reddish]
      orange: [orange, orangey, orangish]
      yellow: [yellow, yellowish]
      green: [green, greenish]
      blue: [blue, bluish]
      purple: [purple, violet]
      pink: [pink, pinkish]
      brown: [brown, brownish]
      black: [black]
      white: [white]
      grey: [grey, gray, greyish, grayish, silver]
  shape:
    names: [shape, shapes, form]
    values:
      round: [round, circular, spherical, ball shaped, ball-shaped, roundish, circle, sphere, like a ball, shaped like a ball, like a circle, like a sphere]
      square: [square, squared, boxy, like a square, square shaped, cube, cubic, like a cube]
      rectangular: [rectangular, oblong, rectangle, like a rectangle, like a box, box shaped, shaped like a box]
      triangular: [triangular, triangle shaped, triangle, like a triangle]
      cylindrical: [cylindrical, cylinder shaped, tube shaped, cylinder, like a cylinder, like a tube, shaped like a tube, tubular]
      oval: [oval, egg shaped, egg-shaped, elliptical, like an egg, shaped like an egg, ellipse]
      flat: [flat]
      long: [long, elongated]
