"""What must not change while the code is restructured: the ``.lanim`` bytes written for every shared skeletal clip.

The table is the SHA-256 of ``compress(clip, profile=..., error=...).to_bytes()`` as main wrote it before the
restructuring (issue 11; ``.lanim`` version 2): a refactor that changes one byte fails here. A deliberate change
of the format bumps its version and records the new digests with the reason in the commit.
"""

from __future__ import annotations

import hashlib

import pytest
from conftest import BVH_UNITS, DATA

from loligo.anim.offline import compress
from loligo.io import load_clip

# (clip, profile, error in metres) -> SHA-256 of the .lanim bytes.
LANIM_SHA256 = {
    ("09_02", "default", 0.0001): "3b8b74fed2ee810a598debd359431d0c39a274707c587b5efeb1b181c6a50d12",
    ("09_02_multi_root", "default", 0.0001): "7d6c03cb82cd111b3993728808168a62bf5f27341328e265b4bdc2e2176c4c6a",
    ("09_02_with_scale", "default", 0.0001): "60fe26d0ffe7e97bcbd37f1754368e98a2fb8cb4765ffb937823ac894edaea3b",
    ("09_02_with_zero_scale", "default", 0.0001): "d682a0fd28fc4b8f82bf820194e836b46d222e1e7f439e7b41a989255cb5ef97",
    ("102_09", "default", 0.0001): "e203ac74bc4fb557361710ad95f41684058193b266a10861521ca20bde88cb48",
    ("103_01", "default", 0.0001): "815fdb91446d0cf55e774f97f8d22efad07031db5dd0238fecb580fa2d3fcc60",
    ("104_30", "default", 0.0001): "fb1e6d4012c4b33cc4301df1fa5b4ab493ad3d13d04935440a313a16121205b8",
    ("127_14", "default", 0.0001): "3f3a6e484e24c9f66211fb7fb2f8c7115f9a790ddae8bcfb188de3a34a50c722",
    ("140_05", "default", 0.0001): "04a1e0f8a477fde51c8c04f31e96eb66ab8cfa0b6b0b5c2937f54b068f430c2b",
    ("49_15", "default", 0.0001): "fe2fa1e8d0461cb6c6081b95dff223b5aa6aca840cdedd3103e3fc16a4d0e746",
    ("76_07", "default", 0.0001): "b05f583a9365e99cf26800396a81d500cd154fc4a3d09ef37f5bbfd0902380b9",
    ("81_16", "default", 0.0001): "c7e810ac21a980255445e6e95f5a140125496ab7f9f0f91d149e38effb1792f3",
    ("82_01", "default", 0.0001): "ac53ff290eaa029bb7875d267569a7d804f9a06c69d4ad797fc65932aee7c1c9",
    ("93_01", "default", 0.0001): "c0754f3192e7efd0bf04de3c1ada032aa37f4f0dd68efff7ead8733f416a5226",
    ("01_01", "default", 0.0001): "4c7c39b3ed36d4292f0febf6d933a6e7ffa578810cb418b820fd2c5fbda20b67",
    ("12_01", "default", 0.0001): "7b00e649d2dbbeb466bdf69704e35dfef8e2e44384c6469192084782cf143aca",
    ("bvhpython_test_mocapbank", "default", 0.0001): "e427dbafb2243ba408766aeea75f3e07ceb156fbea91950718f26828fdca2432",
    ("ofxbvh_vicon_daito", "default", 0.0001): "ea4430089cd9326cac15641e93f6f67bb2cdf2c71ac0f67382f8e8a5abf1deb8",
    ("pybvh_bvh_test1", "default", 0.0001): "ea4da041eb82f0583137ec39b9be690b892366cf02b25b5925613c433419cb95",
    ("pybvh_bvh_test2", "default", 0.0001): "dd5c2f7c8ef60b649ac1b3c7c0c7b6d2cac455c6ce53e9e1b6a02b8742cde543",
    ("pybvh_bvh_test3_fingers", "default", 0.0001): "ff1fdfa1604ff45334305de42790c5f8826550b08dc754b7b5a06bddeb05c739",
    (
        "pymo_AV_8Walk_Meredith_HVHA_Rep1",
        "default",
        0.0001,
    ): "cd22e81a33552a12cf6039e59aec89e1a7e52a42b5f05d58ce01102719e7245c",
    ("09_02", "default", 0.01): "066aa9c7ac310ed6228151d6dd03380314f0e845f67e64e378c506570b506dbb",
    ("09_02_multi_root", "default", 0.01): "c31f564f88f58040d56bf04b84078ab481a116e461133099fd5432f20c8a71d2",
    ("09_02_with_scale", "default", 0.01): "45ce062a6037fd58d46b0794c4c1a759f60bcb66d1a15d181d9bc6df1eb5efc0",
    ("09_02_with_zero_scale", "default", 0.01): "45ce062a6037fd58d46b0794c4c1a759f60bcb66d1a15d181d9bc6df1eb5efc0",
    ("102_09", "default", 0.01): "8aa6635452537c8090f045bb7f68b53786bb22c514a43c7e2536cff885e2bb29",
    ("103_01", "default", 0.01): "4fd52dfecf5514bd80740818d323eb6aa6f12713cb435f40ca9677af28f40422",
    ("104_30", "default", 0.01): "ec71564f8d4d98b14f87f4cdc65086523342aff4ca835947d35e048ccd06c57c",
    ("127_14", "default", 0.01): "cc93d1883c29f28e16151b3d5b59c5f5fc508d0851cdf8a03177022d6dc651fd",
    ("140_05", "default", 0.01): "e557f6ba7968501703cb8dac9a563224ab12336e5effd5d1dae030f7c991e210",
    ("49_15", "default", 0.01): "44025808838c11f7e143f2b06e32c248f23f6bd3f7f5b64208cdf8389ec83c58",
    ("76_07", "default", 0.01): "c69c5d53c8b76ea472b05eafe83a47e59b635048add50c0be50ff757ac0e08da",
    ("81_16", "default", 0.01): "9e741e9beb4c8d5a5907e6aebd23db6c2b2299703f1155d8bddc46230b8d4ede",
    ("82_01", "default", 0.01): "54e1e1b524e581ee392a5cfa27496a63975d679806f990ca820270e35e3d31b1",
    ("93_01", "default", 0.01): "a996340fce41caacc05d1678fd6b6230528ef16cb9311c955cc5ad19c629d8ba",
    ("01_01", "default", 0.01): "9ee89e9ea8edd68ff03f378edf8af9d340e24a24ff9330e3d4537a69a921ec79",
    ("12_01", "default", 0.01): "7730e437e55ac5797fca4b01eba5e2862cf29f27be1f9623521a5a62ec932fe7",
    ("bvhpython_test_mocapbank", "default", 0.01): "d80773f6546fd3ddadbb7d68d117d100bcdaf9caa36fce6b3887d9a377a5247c",
    ("ofxbvh_vicon_daito", "default", 0.01): "6515471300dbb7d31eb398eb3dbe29812d75d304aa70d9c14960aa605249e071",
    ("pybvh_bvh_test1", "default", 0.01): "677e457af41a85b6673ad08195dece907f452d86ddd297c0ccbde88b70886448",
    ("pybvh_bvh_test2", "default", 0.01): "14d7691efd138542ba50377fab9aac5184a50c301c68cb2f188af5295327d2b7",
    ("pybvh_bvh_test3_fingers", "default", 0.01): "8cde63873f231b89fcd0954512ea5c370e207ec2d62c0b34298a5d27f375c6ee",
    (
        "pymo_AV_8Walk_Meredith_HVHA_Rep1",
        "default",
        0.01,
    ): "68bb406002e7c28f1156e35bbe81c50add029561a0f1b7ab539a62cf8934ab3d",
    ("09_02", "bitsquid", 0.01): "e51d4a5bff9b1a530a3b6d5ffe61f5a6e13c0889632efa4574d20e22405b47a4",
    ("09_02_multi_root", "bitsquid", 0.01): "8dc9bf641a3e876785dbf8e15e4860a18e35dfb3469ec3bcb9660538db7be449",
    ("09_02_with_scale", "bitsquid", 0.01): "b8f1aee4833a605612a6e866228eb3464d01475c2a77f4a0b2494873924f606c",
    ("09_02_with_zero_scale", "bitsquid", 0.01): "b8f1aee4833a605612a6e866228eb3464d01475c2a77f4a0b2494873924f606c",
    ("102_09", "bitsquid", 0.01): "ce2dc5838ef72a26dc4960513eceb1ccb2d9a45e35dfe85e1f15aca34aef1a53",
    ("103_01", "bitsquid", 0.01): "62dda3678db277adacb158e8496dfbe4525a9a60ecb04cdeb6accf9d57b1d1b6",
    ("104_30", "bitsquid", 0.01): "24a2c86d00a1d1f5b94d5e0c020505fa9e5bc0bd843edf7b35c8173b0e30cd49",
    ("127_14", "bitsquid", 0.01): "2bf65c08dcddd9db9eaad800b3155ad3253d2c7481e7ab5dfb5d0c54c919d922",
    ("140_05", "bitsquid", 0.01): "652ec03f3aecad43d33c342b417d86000f2461765462b803e7146ecba5619f13",
    ("49_15", "bitsquid", 0.01): "29eaf4a3769e2b5b55202ca2db96b5897bba081c4a7f1f29da1a9c3bf70fb7f6",
    ("76_07", "bitsquid", 0.01): "98d3a55cdeb6b320032288d97bbf02fca160d230550184b4ec341833d7138205",
    ("81_16", "bitsquid", 0.01): "aa819967fe964a6dfbea2c96be336427711d2eb1fa29fa08dcfa872bbe3fb7b7",
    ("82_01", "bitsquid", 0.01): "8cdc2b43963c2912cc73748e36fe29dc116c680d91d117274c2e10d9fd093fcf",
    ("93_01", "bitsquid", 0.01): "2c6ffdfd337df56f29d940dcf1fa5e5e0b382dcc06cfee8d807b505929bd326d",
    ("01_01", "bitsquid", 0.01): "38e5e67f484f8e8238d66c3b5a42e9a08cf07885385472d34b396f20a6386ddb",
    ("12_01", "bitsquid", 0.01): "de6f3d1bc1e5113c6f96e97cc775b920812c11f80a765f14d5e01a9772b5aaf4",
    ("bvhpython_test_mocapbank", "bitsquid", 0.01): "2aacede6bfccaf35fa0e7f81d65a32d8ddee99be8fd02db926807d728d7bcb14",
    ("ofxbvh_vicon_daito", "bitsquid", 0.01): "43871d6ecdd9ad558c4f7649187c82ec40b53896629f76eca90df21fe320fe75",
    ("pybvh_bvh_test1", "bitsquid", 0.01): "ec8b19cb7e847bee806848ae33e8f9a78937c70db294c71ad39c111497c2d7dd",
    ("pybvh_bvh_test2", "bitsquid", 0.01): "53340633a7c27c93c97183322d469334ea76267a620a140ee66b18789eda72e4",
    ("pybvh_bvh_test3_fingers", "bitsquid", 0.01): "e75d3e9f848ed7e4338fb5a4f5aff10e620c911d99a33e587ae5b48f6acda62f",
    (
        "pymo_AV_8Walk_Meredith_HVHA_Rep1",
        "bitsquid",
        0.01,
    ): "30f674c710df59470debf4c8b03dd181456a4a352c11f95cc5dd64a73492fbc1",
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
