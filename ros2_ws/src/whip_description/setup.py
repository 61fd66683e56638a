from setuptools import find_packages, setup

package_name = 'whip_description'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/urdf', ['urdf/whip_arm.urdf']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        "The robot description of the study's 4-DOF arm: a URDF with its ros2_control "
        'block (effort commands, position and velocity states), built from the study.'
    ),
    license='Apache-2.0',
)
