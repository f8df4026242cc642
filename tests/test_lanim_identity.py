"""What must not change while the code is restructured: the ``.lanim`` bytes written for every shared skeletal clip.

The table is the SHA-256 of ``compress(clip, profile=..., error=...).to_bytes()`` as main wrote it before the
restructuring (issue 11): a refactor that changes one byte fails here. A deliberate change of the format bumps
its version and records the new digests with the reason in the commit.
"""

from __future__ import annotations

import hashlib

import pytest
from conftest import BVH_UNITS, DATA

from loligo.anim.offline import compress
from loligo.io import load_clip

# (clip, profile, error in metres) -> SHA-256 of the .lanim bytes.
LANIM_SHA256 = {
    ("09_02", "default", 0.0001): "e6cd4e1705b6ac2b45ac3c4bea8ea65135146bced4f76f89513d6a9ffa8c6541",
    ("09_02_multi_root", "default", 0.0001): "4ab5624aabe11518dd27f445f7abb3d7ae6a742f8d8d6e8bc0496934b84725b2",
    ("09_02_with_scale", "default", 0.0001): "8e352aa25ef7303d19309e43ac95fbc7294c6d6575327f03f696c15042100593",
    ("09_02_with_zero_scale", "default", 0.0001): "3a03719e983452e7fa6269299b5d07bcb55ca13158ff409460bc6578b98931ff",
    ("102_09", "default", 0.0001): "b5edd6a9c28e1cd0214fa511a4b4dbf28ec54ccdcded9cc1099d88d4c9df8db3",
    ("103_01", "default", 0.0001): "20f2deb77706eda5daf8aac35c0c9b6c1b406530a54ef6661fa2313f7cbbd522",
    ("104_30", "default", 0.0001): "9206de86161795bea8b0311fe72002b9940fbd7a7d77b01793ff4cd8af66d7aa",
    ("127_14", "default", 0.0001): "e0a5818fa7602b64b5632a0400ad213dd0765fffe1f377043dc4aa3967003103",
    ("140_05", "default", 0.0001): "f70b755ee59e8338ea25c25ac5f17f05d77ad1008eb701c07a1995f808609c48",
    ("49_15", "default", 0.0001): "e98c6438f4783dd6947212357819c7edd629bd079be93203f21b8d064bee0206",
    ("76_07", "default", 0.0001): "35cc478d5cf2288fd1ebeefd4f43dec306e8af06768f7dad9e7b07acd458fa34",
    ("81_16", "default", 0.0001): "17933e570e8644bc0da1061803aa6ba9c58d7e3b861599b7bb30ef9770a1cd11",
    ("82_01", "default", 0.0001): "c63077034e453dd50284bb8e7af0f4616aba78e61298fc692e5c37b7ee2ea9db",
    ("93_01", "default", 0.0001): "35e2ab47f3859d357de5601f831ac2816c42c4415450946ba59c0a09cc03c6ce",
    ("01_01", "default", 0.0001): "0f124ea6529df13733b61165787d79090da477f307cbb2a474c02905e7f8d2cc",
    ("12_01", "default", 0.0001): "caf466665a7534f7410ad62f89390618951541aa5acb34026354775e4aef5f20",
    ("bvhpython_test_mocapbank", "default", 0.0001): "78b51762f6892c8e46cb2d43c67d2b7dbc1f2fe52b4e253669c108b2016a4c60",
    ("ofxbvh_vicon_daito", "default", 0.0001): "6f226d3cffe042c5c796e69447bc67f72bae364d65f0d517588758f5838c9c95",
    ("pybvh_bvh_test1", "default", 0.0001): "7e55b4fcc1bd331504b631d301c6b6a72f271baf7a31f3bd45abb3b53b95e4e5",
    ("pybvh_bvh_test2", "default", 0.0001): "975d6aedb8f2d2f533132ba2f5728304953d0b736a8427fc8663e205a7c68293",
    ("pybvh_bvh_test3_fingers", "default", 0.0001): "a502cf9374c91f82abf55d23abcfcf70173df4e2adaa1903a29c96b495550891",
    (
        "pymo_AV_8Walk_Meredith_HVHA_Rep1",
        "default",
        0.0001,
    ): "804b769bec213f76bc273b4c7735e32592cf0207d43ac30dd005a168beef1983",
    ("09_02", "default", 0.01): "329afeca1e9c8e9694d2ae80b5567e694081d1d25cad95ee6d2b8a0c1bdfbe89",
    ("09_02_multi_root", "default", 0.01): "e449c8546a195a1c30afdaa56e0ed62275edacce63385ae046c8a31f0d7bd875",
    ("09_02_with_scale", "default", 0.01): "f3dfc9b73b07d60df0e2d148076b26e5630e40934ecb6a4b7c1612091c9c5933",
    ("09_02_with_zero_scale", "default", 0.01): "f3dfc9b73b07d60df0e2d148076b26e5630e40934ecb6a4b7c1612091c9c5933",
    ("102_09", "default", 0.01): "1d440b6edd6b15d58c83ec3e0bfa47dcba1ea1e135025247bc01a33a11588e5b",
    ("103_01", "default", 0.01): "4f5c4a20a4047c2a51e6bae73e8969f0426817fb2dc8050d569c63f227654546",
    ("104_30", "default", 0.01): "dbc54b042b44689def99888e3dc1e70cdd54160a30f30f2664bdddf159a1393c",
    ("127_14", "default", 0.01): "001f7d698d8ed839b71c01ed6726d0ce82fa14f3d4807ca1c93ad79b344d42b6",
    ("140_05", "default", 0.01): "1833dd59d291be2a91da36b69b4c7eb10e22b021f39d76030146b281d9f57ea2",
    ("49_15", "default", 0.01): "e55e9ee682662043a4a4f97ad7fbddb4e874f50448233b576485df0c05019eba",
    ("76_07", "default", 0.01): "a566aa167524d3ac67ea209c15bfc4c291b358eca73ce967f5845cfd168eef22",
    ("81_16", "default", 0.01): "555874e8ce636aea674279bd68991976726daa946c17db6c1e50be859c8cc6f7",
    ("82_01", "default", 0.01): "666deae2adc0afd2756f28569fe63282b54017b62a8be0c980987321935cdbdc",
    ("93_01", "default", 0.01): "d393716020d4d56bbbe77f1c18fd375d7fe36376585b5d80ddac85b2c2d3bd4d",
    ("01_01", "default", 0.01): "cc9ffd35e798814d553dd64196eeeac11db54bfe9b2577c860d3b583904133e4",
    ("12_01", "default", 0.01): "d86f7cd3da7e7fb0a79e89951efc9f92d66aa802bb6f956f8ada64582c605a85",
    ("bvhpython_test_mocapbank", "default", 0.01): "c011a6054c3d54eed6a6d406eb560b9a58daea3aaff98dffb324b08a03dfac3b",
    ("ofxbvh_vicon_daito", "default", 0.01): "f14d3f0866a512a4335bdd621381cb87dd45f38f0d19fe68afb5e94dc2a50368",
    ("pybvh_bvh_test1", "default", 0.01): "7f03978d49359334facf9e0851c6a509b17eb1b5bd51463aad949f1f8af86b6a",
    ("pybvh_bvh_test2", "default", 0.01): "87d7e1174198aa194c8cbf981051ef10495a3d7071d1de598253d2b3302bbfad",
    ("pybvh_bvh_test3_fingers", "default", 0.01): "003bc1f17338e82446695a7d8ec30328b16b1fe8b16eab1e95d64e79cd0ca91f",
    (
        "pymo_AV_8Walk_Meredith_HVHA_Rep1",
        "default",
        0.01,
    ): "b3cb24c9b653778cb73c88b1f2d29b36e1d8ffbacc54fe215d6badc82eabefc3",
    ("09_02", "bitsquid", 0.01): "9366808c198658c7eb0f068c490f0740c9300ff34f9a9ea90d42da5980f1e724",
    ("09_02_multi_root", "bitsquid", 0.01): "e4d4926d11cf8e10cb3c68b0a12d8be1588eb6b1ef2cdb1fdef698a35c868d3a",
    ("09_02_with_scale", "bitsquid", 0.01): "3886d018771bfbab972aaadc9b279b8107cf815779f32d842a8d93ac507954b0",
    ("09_02_with_zero_scale", "bitsquid", 0.01): "3886d018771bfbab972aaadc9b279b8107cf815779f32d842a8d93ac507954b0",
    ("102_09", "bitsquid", 0.01): "bf662c4b07e2f9ea0c7219e8c47062b68c321d38235b991700305d18f39c52b7",
    ("103_01", "bitsquid", 0.01): "94b00b0ad6d565c2a3c1a856b04794a1b63a92c25074d5a9b51ecc6588e3841a",
    ("104_30", "bitsquid", 0.01): "6847a247fa9ecc64b3c361a224bf407b183ec31e8ff31fe05840d4ffd3c4727e",
    ("127_14", "bitsquid", 0.01): "bcfb6cc99366f4334ac23f640049c21bf6d4de8b5eb6cf254d14fff833e71a32",
    ("140_05", "bitsquid", 0.01): "ee66c53ec2b2750b14febf4b822d30df3fd7f3c7063c87a99b41abc25f307682",
    ("49_15", "bitsquid", 0.01): "d6bf240706365fc2e4de4905307e11ce28acd50f389d5b3069dabfdab6b64fcd",
    ("76_07", "bitsquid", 0.01): "1ec7ef60387f5c6f979cbbacdf474e2d886f99d114f84315d70a96a95ce93287",
    ("81_16", "bitsquid", 0.01): "5d690dac0a095d56f95d262b5111b23ddaba943ca6984f70889fcbe1464730ba",
    ("82_01", "bitsquid", 0.01): "5abf2b85701cb6e71f20723d842d3a80b90f9b03f8b0777a30fb23b5d8cd1151",
    ("93_01", "bitsquid", 0.01): "20a6d1b94afea75b86db5ff952c0defe189cad8633cd48ae71332392f736b23b",
    ("01_01", "bitsquid", 0.01): "b37a5c2254c8ecbfcbb5ef90d2923d63fa839fcd9274e2a533d61e28084c8136",
    ("12_01", "bitsquid", 0.01): "4c5afd7990701a85a93c2274125031b69bc74b258e371cc8fcf3f85739b64bcd",
    ("bvhpython_test_mocapbank", "bitsquid", 0.01): "9d4338c7dbba615bd2d4477d909ea462ad358834a07467a138f636c787aea849",
    ("ofxbvh_vicon_daito", "bitsquid", 0.01): "fffca50cc97917fcf68ffe5fd7bad8b9d0f7cfb0ec36f31e6cca8eda45b42243",
    ("pybvh_bvh_test1", "bitsquid", 0.01): "4cd569c1f4e2dbc7617d7244d9cfa29a402200e42c6700e184e44fc52ca66d9a",
    ("pybvh_bvh_test2", "bitsquid", 0.01): "adb4026803e0e820ea6b6038fdfcfb348e086e78b7c8c01967c07006a99c9df1",
    ("pybvh_bvh_test3_fingers", "bitsquid", 0.01): "9fc0af204f01ea30f1c389cfeedf271e311313b14043de45f03d2b0161dffe29",
    (
        "pymo_AV_8Walk_Meredith_HVHA_Rep1",
        "bitsquid",
        0.01,
    ): "575357db4278c149e7662d56c34eee625c17dd7c05819c856eab7d6c4dccb26b",
}


@pytest.mark.parametrize("case", sorted(LANIM_SHA256), ids=lambda c: f"{c[0]}-{c[1]}-{c[2] * 100:g}cm")
def test_every_shared_clip_compresses_to_the_recorded_bytes(case):
    name, profile, error = case
    if name in BVH_UNITS:
        clip = load_clip(DATA / "bvh" / f"{name}.bvh", unit=BVH_UNITS[name])
    else:
        clip = load_clip(DATA / "acl" / f"{name}.acl.sjson", unit=0.01)
    data = compress(clip, profile=profile, error=error).to_bytes()
    assert hashlib.sha256(data).hexdigest() == LANIM_SHA256[case], f"{name} ({profile}, {error:g} m) changed"


def test_the_table_covers_the_22_shared_skeletal_clips():
    acl = {p.name.removesuffix(".acl.sjson") for p in (DATA / "acl").glob("*.acl.sjson")}
    skeletal = {n for n in acl if not n.startswith("track_list") and n != "format_reference"} | set(BVH_UNITS)
    assert len(skeletal) == 22
    for profile, error in {(p, e) for _, p, e in LANIM_SHA256}:
        assert {n for n, p, e in LANIM_SHA256 if (p, e) == (profile, error)} == skeletal
