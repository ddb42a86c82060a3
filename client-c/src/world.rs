//! The collision world, shared by every session of the daemon: the `RDK_SHAPE_*` obstacle
//! shapes and `rdk_world_add`, `_move`, `_remove`, `_clear`, `_set_min_distance`.

use std::ffi::c_char;

use crate::args::{array_arg, str_arg};
use crate::client::rdk_client;
use crate::codes::{RDK_E_ARGUMENT, RDK_E_NULL, RDK_E_PANIC};
use crate::error::{fail, guard, rdk_error, report, Failure};

/// Obstacle shapes ([`rdk_world_add`]): a ball, `size[0]` its radius.
pub const RDK_SHAPE_SPHERE: u32 = 0;
/// A capsule along the obstacle's local z: `size[0]` radius, `size[1]` half length.
pub const RDK_SHAPE_CAPSULE: u32 = 1;
/// A box: `size` its half extents along local x, y, z.
pub const RDK_SHAPE_BOX: u32 = 2;
/// A half-space: the free side is local +z of the plane through the position (`size` unused).
pub const RDK_SHAPE_HALFSPACE: u32 = 3;

/// Runs one world change through the client, reporting into `err`.
fn world_change(
    client: *mut rdk_client,
    err: *mut rdk_error,
    change: impl FnOnce() -> Result<rangedik_client::protocol::WorldChange, Failure>,
) -> i32 {
    let result = guard(Err(fail(RDK_E_PANIC, "panic in a world update")), || {
        // SAFETY: the public functions' contract: NULL or a live handle.
        let client = unsafe { client.as_ref() }.ok_or(fail(RDK_E_NULL, "client is NULL"))?;
        let change = change()?;
        client.client.update_world(vec![change])?;
        Ok(())
    });
    report(err, result)
}

/// Adds obstacle `id` (1 to 63 bytes, new) of `shape` (`RDK_SHAPE_*`) at `position` and
/// `quaternion_xyzw` in the world frame; `size` as the shape says (NULL for a half-space). Every
/// session of the daemon avoids it from its next tick; `RDK_E_REFUSED` (nothing changed) for a
/// duplicate id, a bad size or a non-unit quaternion.
///
/// # Safety
/// `client` is NULL or a live handle; `id` is NULL or a NUL-terminated string; `position` has 3,
/// `quaternion_xyzw` 4 and `size` (NULL allowed for a half-space) 3 readable doubles; `err` is
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_world_add(
    client: *mut rdk_client,
    id: *const c_char,
    shape: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    size: *const f64,
    err: *mut rdk_error,
) -> i32 {
    use rangedik_client::protocol::{ObstacleShape, WorldChange};
    world_change(client, err, || {
        // SAFETY: the caller's contract.
        let id = unsafe { str_arg(id, "id is NULL") }?.to_owned();
        // SAFETY: the caller's contract.
        let (position, quaternion) = unsafe {
            (
                array_arg::<3>(position, "position is NULL")?,
                array_arg::<4>(quaternion_xyzw, "quaternion_xyzw is NULL")?,
            )
        };
        let size = || {
            // SAFETY: the caller's contract.
            unsafe { array_arg::<3>(size, "size is NULL (this shape needs its sizes)") }
        };
        let shape = match shape {
            RDK_SHAPE_SPHERE => ObstacleShape::Sphere { radius: size()?[0] },
            RDK_SHAPE_CAPSULE => {
                let s = size()?;
                ObstacleShape::Capsule {
                    radius: s[0],
                    half_length: s[1],
                }
            }
            RDK_SHAPE_BOX => ObstacleShape::Box {
                half_extents: size()?,
            },
            RDK_SHAPE_HALFSPACE => ObstacleShape::HalfSpace,
            _ => return Err(fail(RDK_E_ARGUMENT, "shape is not an RDK_SHAPE_* value")),
        };
        Ok(WorldChange::Add {
            id,
            shape,
            position,
            quaternion,
        })
    })
}

/// Moves obstacle `id` to `position`, `quaternion_xyzw` (world frame).
///
/// # Safety
/// As [`rdk_world_add`].
#[no_mangle]
pub unsafe extern "C" fn rdk_world_move(
    client: *mut rdk_client,
    id: *const c_char,
    position: *const f64,
    quaternion_xyzw: *const f64,
    err: *mut rdk_error,
) -> i32 {
    world_change(client, err, || {
        // SAFETY: the caller's contract.
        let id = unsafe { str_arg(id, "id is NULL") }?.to_owned();
        // SAFETY: the caller's contract.
        let (position, quaternion) = unsafe {
            (
                array_arg::<3>(position, "position is NULL")?,
                array_arg::<4>(quaternion_xyzw, "quaternion_xyzw is NULL")?,
            )
        };
        Ok(rangedik_client::protocol::WorldChange::Move {
            id,
            position,
            quaternion,
        })
    })
}

/// Removes obstacle `id`.
///
/// # Safety
/// As [`rdk_world_add`].
#[no_mangle]
pub unsafe extern "C" fn rdk_world_remove(
    client: *mut rdk_client,
    id: *const c_char,
    err: *mut rdk_error,
) -> i32 {
    world_change(client, err, || {
        // SAFETY: the caller's contract.
        let id = unsafe { str_arg(id, "id is NULL") }?.to_owned();
        Ok(rangedik_client::protocol::WorldChange::Remove { id })
    })
}

/// Removes every obstacle.
///
/// # Safety
/// `client` is NULL or a live handle; `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_world_clear(client: *mut rdk_client, err: *mut rdk_error) -> i32 {
    world_change(client, err, || {
        Ok(rangedik_client::protocol::WorldChange::Clear)
    })
}

/// Sets the smallest allowed robot–obstacle distance (m, finite, >= 0).
///
/// # Safety
/// `client` is NULL or a live handle; `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_world_set_min_distance(
    client: *mut rdk_client,
    min_distance: f64,
    err: *mut rdk_error,
) -> i32 {
    world_change(client, err, || {
        Ok(rangedik_client::protocol::WorldChange::MinDistance(
            min_distance,
        ))
    })
}
