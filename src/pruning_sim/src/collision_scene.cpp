#include "pruning_sim/collision_scene.h"

#include <stdexcept>

#include <btBulletCollisionCommon.h>

namespace pruning_sim {
namespace {

constexpr int kRobotGroup = 1;
constexpr int kWorldGroup = 2;
constexpr double kMargin = 0.0005;

btTransform ToBullet(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d& r = t.linear();
  btMatrix3x3 basis(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1),
                    r(2, 2));
  return btTransform(basis,
                     btVector3(t.translation().x(), t.translation().y(), t.translation().z()));
}

// Pose whose z axis runs from p0 to p1, centred between them.
Eigen::Isometry3d SegmentPose(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d axis = (p1 - p0).normalized();
  t.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
  t.translation() = 0.5 * (p0 + p1);
  return t;
}

}  // namespace

std::vector<CollisionPart> GrownParts(const std::vector<CollisionPart>& parts, double clearance) {
  if (!(clearance >= 0)) throw std::invalid_argument("GrownParts: clearance must be >= 0");
  std::vector<CollisionPart> grown = parts;
  for (CollisionPart& p : grown) {
    switch (p.shape) {
      case CollisionPart::Shape::kBox:  // full extents
        p.size += Eigen::Vector3d::Constant(2 * clearance);
        break;
      case CollisionPart::Shape::kCylinder:  // (r, r, length)
        p.size += Eigen::Vector3d(clearance, clearance, 2 * clearance);
        break;
      case CollisionPart::Shape::kSphere:  // (r, r, r)
        p.size += Eigen::Vector3d::Constant(clearance);
        break;
    }
  }
  return grown;
}

struct CollisionScene::Impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};

  struct Object {
    std::unique_ptr<btCollisionShape> shape;
    std::unique_ptr<btCollisionObject> object;
    std::string name;                                       // world object name or robot link
    Eigen::Isometry3d lMp = Eigen::Isometry3d::Identity();  // robot parts: pose in the link
    bool robot = false;
    bool sways = false;
    CollisionCylinder cylinder;  // world cylinders: rest geometry
  };
  std::vector<std::unique_ptr<Object>> world_objects;
  std::vector<std::unique_ptr<Object>> robot_objects;

  Object* Add(std::unique_ptr<btCollisionShape> shape, const Eigen::Isometry3d& pose, bool robot) {
    std::unique_ptr<Object> o(new Object);
    shape->setMargin(kMargin);
    o->shape = std::move(shape);
    o->object.reset(new btCollisionObject);
    o->object->setCollisionShape(o->shape.get());
    o->object->setWorldTransform(ToBullet(pose));
    o->object->setUserPointer(o.get());
    o->robot = robot;
    world.addCollisionObject(o->object.get(), robot ? kRobotGroup : kWorldGroup,
                             robot ? kWorldGroup : kRobotGroup);
    Object* raw = o.get();
    (robot ? robot_objects : world_objects).push_back(std::move(o));
    return raw;
  }

  void Remove(std::vector<std::unique_ptr<Object>>* objects) {
    for (auto& o : *objects) world.removeCollisionObject(o->object.get());
    objects->clear();
  }

  Object* AddCylinder(const CollisionCylinder& c) {
    const double half = 0.5 * (c.p1 - c.p0).norm();
    std::unique_ptr<btCollisionShape> shape(
        new btCylinderShapeZ(btVector3(c.radius, c.radius, half)));
    Object* o = Add(std::move(shape), SegmentPose(c.p0, c.p1), false);
    o->name = c.name;
    o->cylinder = c;
    o->sways = c.sway0.first.direction.squaredNorm() + c.sway0.second.direction.squaredNorm() +
                   c.sway1.first.direction.squaredNorm() + c.sway1.second.direction.squaredNorm() >
               0;
    return o;
  }
};

CollisionScene::CollisionScene() : impl_(new Impl) {}

CollisionScene::~CollisionScene() {
  impl_->Remove(&impl_->world_objects);
  impl_->Remove(&impl_->robot_objects);
}

void CollisionScene::SetWorld(const Orchard& orchard) {
  impl_->Remove(&impl_->world_objects);
  for (const CollisionCylinder& c : orchard.CollisionCylinders()) impl_->AddCylinder(c);
  std::unique_ptr<btCollisionShape> ground(
      new btStaticPlaneShape(btVector3(0, 0, 1), orchard.ground_z));
  Impl::Object* o = impl_->Add(std::move(ground), Eigen::Isometry3d::Identity(), false);
  o->name = "ground";
  impl_->world.updateAabbs();
}

int CollisionScene::AddWorldCylinder(const CollisionCylinder& cylinder) {
  impl_->AddCylinder(cylinder)->sways = false;
  return static_cast<int>(impl_->world_objects.size()) - 1;
}

void CollisionScene::SetWorldCylinderPose(int handle, const Eigen::Isometry3d& wMo) {
  if (handle < 0 || handle >= static_cast<int>(impl_->world_objects.size())) {
    throw std::out_of_range("CollisionScene::SetWorldCylinderPose: bad handle");
  }
  Impl::Object& o = *impl_->world_objects[handle];
  o.object->setWorldTransform(ToBullet(wMo * SegmentPose(o.cylinder.p0, o.cylinder.p1)));
}

void CollisionScene::ApplyWind(double amplitude, double frequency, double time) {
  for (auto& o : impl_->world_objects) {
    if (!o->sways) continue;
    const CollisionCylinder& c = o->cylinder;
    const Eigen::Vector3d p0 =
        c.p0 + SwayOffset(c.sway0.first, c.sway0.second, amplitude, frequency, time);
    const Eigen::Vector3d p1 =
        c.p1 + SwayOffset(c.sway1.first, c.sway1.second, amplitude, frequency, time);
    o->object->setWorldTransform(ToBullet(SegmentPose(p0, p1)));
  }
}

void CollisionScene::SetRobot(const std::vector<CollisionPart>& parts) {
  impl_->Remove(&impl_->robot_objects);
  for (const CollisionPart& p : parts) {
    std::unique_ptr<btCollisionShape> shape;
    switch (p.shape) {
      case CollisionPart::Shape::kBox:
        shape.reset(
            new btBoxShape(btVector3(0.5 * p.size.x(), 0.5 * p.size.y(), 0.5 * p.size.z())));
        break;
      case CollisionPart::Shape::kCylinder:
        shape.reset(new btCylinderShapeZ(btVector3(p.size.x(), p.size.x(), 0.5 * p.size.z())));
        break;
      case CollisionPart::Shape::kSphere:
        shape.reset(new btSphereShape(p.size.x()));
        break;
    }
    Impl::Object* o = impl_->Add(std::move(shape), p.lMp, true);
    o->name = p.link;
    o->lMp = p.lMp;
  }
}

void CollisionScene::UpdateRobot(const std::map<std::string, Eigen::Isometry3d>& link_poses) {
  for (auto& o : impl_->robot_objects) {
    const auto it = link_poses.find(o->name);
    if (it == link_poses.end())
      throw std::invalid_argument("CollisionScene: no pose for link " + o->name);
    o->object->setWorldTransform(ToBullet(it->second * o->lMp));
  }
}

std::vector<ContactInfo> CollisionScene::Query() {
  impl_->world.performDiscreteCollisionDetection();
  std::map<std::pair<std::string, std::string>, ContactInfo> deepest;
  btDispatcher* dispatcher = impl_->world.getDispatcher();
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
    const auto* a = static_cast<const Impl::Object*>(manifold->getBody0()->getUserPointer());
    const auto* b = static_cast<const Impl::Object*>(manifold->getBody1()->getUserPointer());
    if (a->robot == b->robot) continue;
    const Impl::Object* robot = a->robot ? a : b;
    const Impl::Object* other = a->robot ? b : a;
    for (int i = 0; i < manifold->getNumContacts(); ++i) {
      const btManifoldPoint& pt = manifold->getContactPoint(i);
      if (pt.getDistance() > 0.0) continue;
      const auto key = std::make_pair(robot->name, other->name);
      const double depth = -pt.getDistance();
      auto it = deepest.find(key);
      if (it == deepest.end() || depth > it->second.penetration) {
        ContactInfo c;
        c.robot_link = robot->name;
        c.world_object = other->name;
        const btVector3 pa = pt.getPositionWorldOnA(), pb = pt.getPositionWorldOnB();
        c.position = Eigen::Vector3d(0.5 * (pa.x() + pb.x()), 0.5 * (pa.y() + pb.y()),
                                     0.5 * (pa.z() + pb.z()));
        c.penetration = depth;
        deepest[key] = c;
      }
    }
  }
  std::vector<ContactInfo> out;
  for (const auto& kv : deepest) out.push_back(kv.second);
  return out;
}

bool CollisionScene::SweepClear(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                double radius) const {
  btSphereShape sphere(static_cast<btScalar>(radius));
  btTransform start = btTransform::getIdentity(), end = btTransform::getIdentity();
  start.setOrigin(btVector3(from.x(), from.y(), from.z()));
  end.setOrigin(btVector3(to.x(), to.y(), to.z()));
  btCollisionWorld::ClosestConvexResultCallback hit(start.getOrigin(), end.getOrigin());
  hit.m_collisionFilterGroup = kRobotGroup;  // as a robot part: only world objects are tested
  hit.m_collisionFilterMask = kWorldGroup;
  impl_->world.convexSweepTest(&sphere, start, end, hit);
  return !hit.hasHit();
}

}  // namespace pruning_sim
