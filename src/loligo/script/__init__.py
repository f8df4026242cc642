"""Game scripts: one declaration of the engine's script interface, bound to Lua (LuaJIT) and to Python."""
