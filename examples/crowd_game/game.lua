-- A crowd as a game script: characters walk to random targets, pick their clip by speed, and react to the
-- "arrived" event (a new target; after three arrivals a character leaves and a new one takes its place).
-- game.py is the same game in Python, line for line; game_numpy.py the same logic on whole arrays.
-- Run it: loligo run examples/crowd_game/game.lua --frames 300 --headless [--set characters=1000]

local ARENA = 40.0        -- metres: targets fall in [-ARENA/2, ARENA/2] on x and z
local ARRIVE = 0.5        -- metres from the target counts as arrived
local RETIRE_AFTER = 3    -- arrivals before a character leaves

-- What survives a hot reload: edit this file while the game runs and the crowd keeps walking.
local crowd = persistent("crowd", {
  units = {}, slots = {}, by_slot = {}, tx = {}, tz = {}, speed = {}, gait = {}, arrivals = {},
})
local GAITS = {}          -- clip index of each gait: walk, jog, run (by the clips' names)
local positions, headings -- bulk buffers: 3 numbers per slot, 1 per slot

local function clip_named(name)
  for c = 0, World.clip_count() - 1 do
    if World.clip_name(c) == name then return c end
  end
  error("no clip named " .. name)
end

local function gait_of(speed)
  if speed < 1.2 then return 1 elseif speed < 2.2 then return 2 end
  return 3
end

local function new_target(i)
  crowd.tx[i] = (World.random() - 0.5) * ARENA
  crowd.tz[i] = (World.random() - 0.5) * ARENA
  crowd.speed[i] = 0.5 + 2.5 * World.random()
  local gait = gait_of(crowd.speed[i])
  if gait ~= crowd.gait[i] then
    crowd.gait[i] = gait
    AnimationPlayer.play(crowd.units[i], GAITS[gait], 0.0)
  end
  AnimationPlayer.set_speed(crowd.units[i], 0.6 + 0.4 * crowd.speed[i])
end

local function spawn(i)
  local x, z = (World.random() - 0.5) * ARENA, (World.random() - 0.5) * ARENA
  local unit = World.spawn(GAITS[1], x, 0.0, z, 0.0)
  crowd.units[i], crowd.slots[i], crowd.gait[i], crowd.arrivals[i] = unit, Unit.slot(unit), 1, 0
  crowd.by_slot[Unit.slot(unit)] = i
  new_target(i)
end

function init()
  GAITS = {clip_named("12_01"), clip_named("127_14"), clip_named("49_15")}
  for i = 1, World.setting("characters", 200) do spawn(i) end
end

function update(dt)
  local n = World.get_positions(positions)
  World.get_headings(headings)
  local units, slots, tx, tz, speed = crowd.units, crowd.slots, crowd.tx, crowd.tz, crowd.speed
  for i = 1, #units do
    local s = slots[i]
    local x, z = positions[3 * s], positions[3 * s + 2]
    local dx, dz = tx[i] - x, tz[i] - z
    local d = math.sqrt(dx * dx + dz * dz)
    if d < ARRIVE then
      if speed[i] > 0 then
        speed[i] = 0
        Events.send("arrived", units[i], d)
      end
    else
      local step = math.min(speed[i] * dt, d)
      positions[3 * s], positions[3 * s + 2] = x + dx / d * step, z + dz / d * step
      headings[s] = math.atan2(dx, dz)
    end
  end
  World.set_positions(positions, n)
  World.set_headings(headings, n)
end

function on_event(event)
  if event.name ~= "arrived" then return end
  local i = crowd.by_slot[Unit.slot(event.unit)]
  crowd.arrivals[i] = crowd.arrivals[i] + 1
  if crowd.arrivals[i] >= RETIRE_AFTER then
    World.destroy(event.unit)
    spawn(i)
  else
    new_target(i)
  end
end

function shutdown()
  print(string.format("crowd_game: %d characters after %d frames", World.unit_count(), World.frame()))
end

-- Buffers are made on every load (they are not persistent): large enough for every slot the crowd can use.
positions = World.buffer(3 * 65536)
headings = World.buffer(65536)
