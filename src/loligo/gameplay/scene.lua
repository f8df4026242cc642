-- The pickup scene's handlers in Lua: the same rules as the Numba kernels in scene.py.
-- Each is called with the event's entities, then its payload values; components are indexed by entity.
local SPEED, RESPAWN, MOD = 1.4, 3.0, 2147483647.0
local GAME = 0  -- the score board (a global entity: reached through add)
local cos, sin, pi = math.cos, math.sin, math.pi

local function lcg(s) return math.fmod(s * 16807.0, MOD) end  -- exact in doubles

function on_think(c, tx, ty, interval, samples)
  local v = velocity[c]
  local vx, vy = v.x, v.y
  local s = lcg(counter[c] * 7919.0 + c + 1.0)
  local best, bx, by = -1e300, 0.0, 0.0
  for i = 0, samples - 1 do
    local angle = 2.0 * pi * i / samples
    local dx, dy = cos(angle), sin(angle)
    s = lcg(s)
    local score = 2.0 * (dx * tx + dy * ty) + (dx * vx + dy * vy) / SPEED + s / MOD - 0.5
    if score > best then best, bx, by = score, dx, dy end
  end
  v.x, v.y = SPEED * bx, SPEED * by
  counter[c] = counter[c] + 1.0
  timer[c] = interval * (0.5 + lcg(s) / MOD)
end

function on_respawn(item, half)
  local s = lcg(counter[item] * 104729.0 + item + 1.0)
  local u = lcg(s)
  local p = position[item]
  p.x, p.y = (2.0 * s / MOD - 1.0) * half, (2.0 * u / MOD - 1.0) * half
  active[item] = 1.0
  counter[item] = counter[item] + 1.0
end

function on_collide(a, b, nx, ny)
  local va, vb = velocity[a], velocity[b]
  local d = (va.x - vb.x) * nx + (va.y - vb.y) * ny
  if d > 0.0 then
    va.x, va.y = va.x - d * nx, va.y - d * ny
    vb.x, vb.y = vb.x + d * nx, vb.y + d * ny
    health[a] = health[a] - 1.0
    health[b] = health[b] - 1.0
    play_sound(1)
  end
end

function on_pickup(c, item)
  if active[item] > 0.0 then
    active[item] = 0.0
    timer[item] = RESPAWN
    inventory[c] = inventory[c] + 1.0
    add(GAME, "score", 1.0)
    local p = position[item]
    spawn_effect(p.x, p.y, 1)
    play_sound(2)
  end
end

function on_aura(player, c, falloff)
  health[c] = math.min(100.0, health[c] + 0.01 * falloff)
  add(player, "charge", falloff)
end
